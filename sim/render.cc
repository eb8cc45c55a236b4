#include "sim/render.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "sim/random.h"

namespace dimkit::sim {
namespace {

double Smooth(double t) { return t * t * (3 - 2 * t); }

// Value noise on an integer lattice, trilinear with smoothstep weights, in [0, 1].
double ValueNoise(const Eigen::Vector3d& p, uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
                iz = static_cast<int64_t>(fz);
  const double tx = Smooth(p.x() - fx), ty = Smooth(p.y() - fy), tz = Smooth(p.z() - fz);
  auto v = [&](int dx, int dy, int dz) {
    return ToUnit(Hash(seed, static_cast<uint64_t>(ix + dx), static_cast<uint64_t>(iy + dy),
                       static_cast<uint64_t>(iz + dz)));
  };
  const double x00 = v(0, 0, 0) + tx * (v(1, 0, 0) - v(0, 0, 0));
  const double x10 = v(0, 1, 0) + tx * (v(1, 1, 0) - v(0, 1, 0));
  const double x01 = v(0, 0, 1) + tx * (v(1, 0, 1) - v(0, 0, 1));
  const double x11 = v(0, 1, 1) + tx * (v(1, 1, 1) - v(0, 1, 1));
  const double y0 = x00 + ty * (x10 - x00), y1 = x01 + ty * (x11 - x01);
  return y0 + tz * (y1 - y0);
}

// Multi-octave noise in [0, 1]: `scale` metres for the coarsest octave.
double Fbm(const Eigen::Vector3d& p, double scale, int octaves, uint64_t seed) {
  double sum = 0, amp = 0.5, norm = 0, f = 1.0 / scale;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * ValueNoise(p * f, seed + o);
    norm += amp;
    amp *= 0.5;
    f *= 2.03;
  }
  return sum / norm;
}

double Tint(uint64_t seed, uint32_t id, double lo, double hi) {
  return lo + (hi - lo) * ToUnit(Hash(seed, 0xA1BE, id));
}

}  // namespace

double Albedo(const CityModel& city, const Primitive& prim, const Eigen::Vector3d& x,
              const Eigen::Vector3d& n, uint64_t seed) {
  const bool up = n.z() > 0.35;
  switch (prim.material) {
    case Material::kGround:
    case Material::kRoad: {
      const double target = city.TargetAlbedo(x.head<2>());
      if (target >= 0) return target;
      const Eigen::Vector2d g = city.ToGrid(x.head<2>());
      if (city.IsMarking(g)) return 0.85;
      if (city.IsRoad(g)) {
        // Asphalt: dark, fine grain, some patches.
        return 0.16 + 0.10 * Fbm(x, 0.6, 4, seed + 10) + 0.06 * Fbm(x, 7.0, 2, seed + 11);
      }
      // Pavement tiles (0.6 m) on a ground of grass-like noise.
      const double grass = 0.2 + 0.16 * Fbm(x, 1.5, 3, seed + 20) + 0.12 * Fbm(x, 0.25, 3, seed + 23);
      const double tx = g.x() / 0.6, ty = g.y() / 0.6;
      const double fx = tx - std::floor(tx), fy = ty - std::floor(ty);
      const bool joint = fx < 0.06 || fy < 0.06;
      const double tiles = 0.45 + 0.12 * ToUnit(Hash(seed, 21, static_cast<uint64_t>(std::floor(tx)),
                                                          static_cast<uint64_t>(std::floor(ty))));
      const double which = Fbm(x, 18.0, 2, seed + 22);
      return which > 0.5 ? (joint ? 0.3 : tiles) : grass;
    }
    case Material::kRoofPlain:
      if (up) return Tint(seed, prim.object_id, 0.45, 0.7);  // no texture at all
      [[fallthrough]];
    case Material::kRoof:
    case Material::kSuperstructure: {
      if (!up) {
        // Facade: a wall colour with windows on a 3 m x 3 m grid.
        const Eigen::Vector2d along(-n.y(), n.x());
        const double h = along.norm() > 1e-9 ? x.head<2>().dot(along.normalized()) : 0;
        const double fh = h / 3.0 - std::floor(h / 3.0), fz = x.z() / 3.0 - std::floor(x.z() / 3.0);
        const bool window = fh > 0.3 && fh < 0.7 && fz > 0.35 && fz < 0.8;
        const double wall = Tint(seed, prim.object_id + 77, 0.45, 0.75);
        return (window ? 0.15 : wall) + 0.08 * (Fbm(x, 0.8, 3, seed + 30) - 0.5);
      }
      const double base = Tint(seed, prim.object_id, 0.3, 0.65);
      if (prim.material == Material::kSuperstructure)
        return base * 0.8 + 0.1 * Fbm(x, 0.5, 3, seed + 40);
      if (n.z() < 0.985) {
        // Pitched roof: tile rows across the slope, 0.35 m apart.
        const Eigen::Vector2d fall = n.head<2>().normalized();
        const double s = x.head<2>().dot(fall) / 0.35;
        const double row = 0.85 + 0.15 * std::cos(2 * M_PI * s);
        return base * row * (0.85 + 0.3 * Fbm(x, 1.2, 4, seed + 50));
      }
      // Flat roof: gravel and stains.
      return base * (0.7 + 0.35 * Fbm(x, 0.9, 3, seed + 60) + 0.25 * Fbm(x, 0.2, 3, seed + 61));
    }
    case Material::kTree:
      return 0.12 + 0.18 * Fbm(x, 0.4, 4, seed + 70);
    case Material::kCar:
      return up ? Tint(seed, prim.object_id, 0.1, 0.9) : 0.2;
    case Material::kFacade:
      break;
  }
  return 0.5;
}

Eigen::Vector3d PixelRay(const PinholeCamera& cam, double u, double v) {
  return (cam.Unproject(u, v, 1.0) - cam.center()).normalized();
}

RenderedView RenderView(const CityModel& city, const PinholeCamera& cam,
                        const RenderSynthOptions& o, uint64_t seed, int view) {
  const Eigen::Vector3d c = cam.center();
  return RenderRays(city, cam.Width(), cam.Height(),
                    [&](double u, double v, Eigen::Vector3d* origin, Eigen::Vector3d* dir) {
                      *origin = c;
                      *dir = PixelRay(cam, u, v);
                    },
                    false, cam.ViewDirection(), o, seed, view);
}

RenderedView RenderRays(const CityModel& city, int w, int h, const RayFunction& ray,
                        bool value_is_height, const Eigen::Vector3d& view_dir,
                        const RenderSynthOptions& o, uint64_t seed, int view) {
  RenderedView out{Image8(w, h), DepthMap(w, h, kInvalidDepth), Raster<int32_t>(w, h, -1),
                   Raster<uint8_t>(w, h, 0)};
  const double az = o.sun_azimuth_deg * M_PI / 180, el = o.sun_elevation_deg * M_PI / 180;
  const Eigen::Vector3d sun(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
  const int ss = o.supersampling;
  const auto& prims = city.geometry.Primitives();
  if (o.bits > 8) out.image16 = Image16(w, h, 0);
  const bool full = o.dark_dn == 0 && o.bright_dn == 0;
  const double dark = full ? 0 : o.dark_dn, bright = full ? std::ldexp(1.0, o.bits) - 1 : o.bright_dn;

  auto shade = [&](const Hit& hit) {
    const Primitive& p = prims[hit.primitive];
    const double albedo = Albedo(city, p, hit.point, hit.normal, seed);
    const double lambert = std::max(0.0, hit.normal.dot(sun));
    double lit = 0;
    if (lambert > 0 && !city.geometry.Occluded(hit.point + hit.normal * 1e-4, sun, 1e-6, 1e4))
      lit = 1;
    return albedo * (o.ambient + (1 - o.ambient) * lambert * lit / std::max(0.2, sun.z()));
  };

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v)
      for (int u = 0; u < w; ++u) {
        // Depth truth: the ray through the pixel centre.
        Eigen::Vector3d origin, d;
        ray(u, v, &origin, &d);
        const Hit centre = city.geometry.Cast(origin, d);
        if (centre.valid()) {
          out.depth.At(u, v) = static_cast<float>(value_is_height ? centre.point.z() : centre.t * d.dot(view_dir));
          out.primitive.At(u, v) = centre.primitive;
          out.face.At(u, v) = centre.normal.z() > 0.35 ? 1 : 2;
        }
        // Appearance: mean radiance over ss x ss sub-pixel rays (the centre ray is reused
        // when ss == 1).
        double sum = 0;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            Hit hit = centre;
            if (ss > 1) {
              const double du = (sx + 0.5) / ss - 0.5, dv = (sy + 0.5) / ss - 0.5;
              Eigen::Vector3d so, sd;
              ray(u + du, v + dv, &so, &sd);
              hit = city.geometry.Cast(so, sd);
            }
            sum += hit.valid() ? shade(hit) : 0.8;  // sky / outside the scene: bright haze
          }
        const double radiance = sum / (ss * ss);
        const double noise = o.noise_dn * HashNormal(Hash(seed, 0x1A9E, view, static_cast<uint64_t>(v) * w + u));
        const double dn = 255.0 * std::pow(std::clamp(radiance * 1.1, 0.0, 1.0), 1 / 1.6) + noise;
        out.image.At(u, v) = static_cast<uint8_t>(std::clamp(std::lround(dn), 0L, 255L));
        if (o.bits > 8)  // the unrounded rendering, on the sensor's own scale
          out.image16.At(u, v) = static_cast<uint16_t>(std::lround(dark + (bright - dark) * std::clamp(dn, 0.0, 255.0) / 255.0));
      }
  });
  return out;
}

}  // namespace dimkit::sim
