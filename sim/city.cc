#include "sim/city.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace dimkit::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Builds half-spaces from grid-frame descriptions.
class PlaneMaker {
 public:
  explicit PlaneMaker(const CityModel& city) : city_(city) {}
  // Plane with grid-frame normal (gx, gy, z) through the grid-frame point (px, py, pz).
  HalfSpace Make(const Eigen::Vector3d& grid_normal, const Eigen::Vector3d& grid_point) const {
    const Eigen::Vector2d n2 = Rotate(grid_normal.head<2>());
    Eigen::Vector3d n(n2.x(), n2.y(), grid_normal.z());
    n.normalize();
    const Eigen::Vector2d p2 = city_.FromGrid(grid_point.head<2>());
    const Eigen::Vector3d p(p2.x(), p2.y(), grid_point.z());
    return {n, n.dot(p)};
  }
  // Vertical walls of a grid-frame rectangle, plus bottom and top planes.
  std::vector<HalfSpace> Box(double x0, double x1, double y0, double y1, double z0,
                             double z1) const {
    return {Make({1, 0, 0}, {x1, 0, 0}), Make({-1, 0, 0}, {x0, 0, 0}),
            Make({0, 1, 0}, {0, y1, 0}), Make({0, -1, 0}, {0, y0, 0}),
            Make({0, 0, -1}, {0, 0, z0}), Make({0, 0, 1}, {0, 0, z1})};
  }

 private:
  Eigen::Vector2d Rotate(const Eigen::Vector2d& v) const {
    const double c = std::cos(city_.rotation), s = std::sin(city_.rotation);
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
  }
  const CityModel& city_;
};

struct Lot {
  double x0, x1, y0, y1;  // grid frame
};

// Cuts [-extent, extent] into alternating blocks and streets.
void CutAxis(Rng& rng, double extent, const CitySynthOptions& o, std::vector<Interval>* blocks,
             std::vector<Interval>* streets) {
  double pos = -extent;
  while (pos < extent) {
    const double block = rng.Uniform(o.block_min_m, o.block_max_m);
    blocks->push_back({pos, pos + block});
    pos += block;
    const double street = rng.Uniform(o.min_street_m, o.max_street_m);
    streets->push_back({pos, pos + street});
    pos += street;
  }
}

}  // namespace

Eigen::Vector2d CityModel::ToGrid(const Eigen::Vector2d& p) const {
  const double c = std::cos(rotation), s = std::sin(rotation);
  const Eigen::Vector2d d = p - centre;
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

Eigen::Vector2d CityModel::FromGrid(const Eigen::Vector2d& g) const {
  const double c = std::cos(rotation), s = std::sin(rotation);
  return Eigen::Vector2d(c * g.x() - s * g.y(), s * g.x() + c * g.y()) + centre;
}

bool CityModel::IsRoad(const Eigen::Vector2d& g) const {
  for (const Interval& s : streets_x)
    if (g.x() >= s.lo && g.x() <= s.hi) return true;
  for (const Interval& s : streets_y)
    if (g.y() >= s.lo && g.y() <= s.hi) return true;
  return false;
}

bool CityModel::IsMarking(const Eigen::Vector2d& g) const {
  for (const auto& [lo, hi] : markings)
    if (g.x() >= lo.x() && g.x() <= hi.x() && g.y() >= lo.y() && g.y() <= hi.y()) return true;
  return false;
}

double CityModel::TargetAlbedo(const Eigen::Vector2d& p) const {
  constexpr double kHalf = 0.4;
  for (const Eigen::Vector3d& t : targets) {
    const double dx = p.x() - t.x(), dy = p.y() - t.y();
    if (std::abs(dx) < kHalf && std::abs(dy) < kHalf) return ((dx > 0) != (dy > 0)) ? 0.92 : 0.04;
  }
  return -1;
}

void PlaceTargets(CityModel* city_ptr, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                  int wanted, uint64_t seed) {
  CityModel& city = *city_ptr;
  Rng rng(Hash(seed, 0x7A26E7));
  for (int attempt = 0; attempt < 50 * wanted && static_cast<int>(city.targets.size()) < wanted;
       ++attempt) {
    const double x = rng.Uniform(lo.x(), hi.x()), y = rng.Uniform(lo.y(), hi.y());
    bool clear = true;
    // The whole target and a margin must be bare terrain (no building, car or tree above it).
    for (double dx : {-0.6, 0.0, 0.6})
      for (double dy : {-0.6, 0.0, 0.6}) {
        const Hit h = city.geometry.Cast({x + dx, y + dy, 1e4}, {0, 0, -1});
        clear &= h.valid() && h.primitive == 0;
      }
    for (const Eigen::Vector3d& t : city.targets) clear &= std::hypot(t.x() - x, t.y() - y) > 3;
    if (clear && !city.IsMarking(city.ToGrid({x, y})))
      city.targets.emplace_back(x, y, city.TerrainHeight(x, y));
  }
}

CityModel GenerateCity(const SynthOptions& options) {
  const CitySynthOptions& o = options.city;
  Rng rng(Hash(options.seed, 0xC17E));
  CityModel city;
  city.width = o.width_m;
  city.depth = o.depth_m;
  city.centre = {o.width_m / 2, o.depth_m / 2};
  city.rotation = o.grid_rotation_deg * kDeg;
  const double slope_dir = rng.Uniform(0, 2 * M_PI);
  const double slope = o.terrain_slope_pct / 100.0;
  city.terrain_a = slope * std::cos(slope_dir);
  city.terrain_b = slope * std::sin(slope_dir);
  city.terrain_c = options.ground_height_m - city.terrain_a * city.centre.x() -
                   city.terrain_b * city.centre.y();
  PlaneMaker planes(city);

  // Terrain: a slab under the sloped plane, bounded by the scene rectangle.
  {
    Primitive t;
    const double zmin = options.ground_height_m - slope * (o.width_m + o.depth_m) - 10;
    Eigen::Vector3d n(-city.terrain_a, -city.terrain_b, 1);
    const double norm = n.norm();
    t.planes = {{n / norm, city.terrain_c / norm},
                {{1, 0, 0}, o.width_m}, {{-1, 0, 0}, 0}, {{0, 1, 0}, o.depth_m}, {{0, -1, 0}, 0},
                {{0, 0, -1}, -zmin}};
    t.material = Material::kGround;
    t.object_class = ObjectClass::kGround;
    t.ComputeBounds({-1, -1, zmin - 1}, {o.width_m + 1, o.depth_m + 1, zmin + 1e4});
    city.geometry.Add(std::move(t));
  }

  // Street grid over the bounding square of the rotated scene.
  const double extent = 0.5 * std::hypot(o.width_m, o.depth_m) + o.block_max_m;
  std::vector<Interval> blocks_x, blocks_y;
  CutAxis(rng, extent, o, &blocks_x, &city.streets_x);
  CutAxis(rng, extent, o, &blocks_y, &city.streets_y);

  // Lots: each block split along its longer side into 1-3 lots with narrow alleys.
  auto inside_scene = [&](double x0, double x1, double y0, double y1, double margin) {
    for (double gx : {x0, x1})
      for (double gy : {y0, y1}) {
        const Eigen::Vector2d p = city.FromGrid({gx, gy});
        if (p.x() < margin || p.y() < margin || p.x() > o.width_m - margin ||
            p.y() > o.depth_m - margin)
          return false;
      }
    return true;
  };
  std::vector<Lot> lots;
  for (const Interval& bx : blocks_x)
    for (const Interval& by : blocks_y) {
      const bool along_x = (bx.hi - bx.lo) >= (by.hi - by.lo);
      const double lo = along_x ? bx.lo : by.lo, hi = along_x ? bx.hi : by.hi;
      const double alley = rng.Uniform(1.0, 2.5);
      // 1-3 lots, each at least 7 m long.
      const int fit = static_cast<int>((hi - lo + alley) / (7.0 + alley));
      const int parts = std::min(rng.Int(1, 3), std::max(fit, 1));
      const double piece = (hi - lo - alley * (parts - 1)) / parts;
      for (int k = 0; k < parts; ++k) {
        const double a = lo + k * (piece + alley), b = a + piece;
        Lot lot = along_x ? Lot{a, b, by.lo, by.hi} : Lot{bx.lo, bx.hi, a, b};
        if (inside_scene(lot.x0, lot.x1, lot.y0, lot.y1, 2.0)) lots.push_back(lot);
      }
    }
  city.lots = static_cast<int>(lots.size());
  DIMKIT_REQUIRE(o.buildings <= static_cast<int>(lots.size()), "city.buildings: ", o.buildings,
                 " buildings do not fit in a ", o.width_m, " x ", o.depth_m,
                 " m scene with these block sizes (room for at most ", lots.size(), ")");
  // Deterministic shuffle, then the first `buildings` lots are built on.
  for (size_t i = lots.size(); i > 1; --i) std::swap(lots[i - 1], lots[rng.Next() % i]);

  auto terrain_min = [&](double x0, double x1, double y0, double y1) {
    double m = 1e300;
    for (double gx : {x0, x1})
      for (double gy : {y0, y1}) {
        const Eigen::Vector2d p = city.FromGrid({gx, gy});
        m = std::min(m, city.TerrainHeight(p.x(), p.y()));
      }
    return m;
  };
  const Eigen::Vector3d lo_bound(-1, -1, -1e4), hi_bound(o.width_m + 1, o.depth_m + 1, 1e4);
  auto add = [&](std::vector<HalfSpace> hs, Material m, ObjectClass c, uint32_t id,
                 bool transparent = false) {
    Primitive p;
    p.planes = std::move(hs);
    p.material = m;
    p.object_class = c;
    p.object_id = id;
    p.semi_transparent = transparent;
    p.ComputeBounds(lo_bound, hi_bound);
    city.geometry.Add(std::move(p));
  };
  auto add_roof_corners = [&](double x0, double x1, double y0, double y1, double z) {
    for (double gx : {x0, x1})
      for (double gy : {y0, y1}) {
        const Eigen::Vector2d p = city.FromGrid({gx, gy});
        city.roof_corners.emplace_back(p.x(), p.y(), z);
      }
  };

  for (int b = 0; b < o.buildings; ++b) {
    const Lot& lot = lots[b];
    const uint32_t id = 1 + b;
    const double setback = rng.Uniform(0.3, 1.5);
    const double x0 = lot.x0 + setback, x1 = lot.x1 - setback;
    const double y0 = lot.y0 + setback, y1 = lot.y1 - setback;
    const double u = rng.Uniform();
    const double eave = o.min_height_m + (o.max_height_m - o.min_height_m) * u * u;
    const double base = terrain_min(x0, x1, y0, y1) - 1.0;
    const double top = base + 1.0 + eave;
    const double kind = rng.Uniform();
    const double w = x1 - x0, h = y1 - y0;
    const bool plain = rng.Chance(o.textureless_fraction);
    const Material roof = plain ? Material::kRoofPlain : Material::kRoof;
    if (kind < o.courtyard_fraction && std::min(w, h) >= 16) {
      const double wing = rng.Uniform(5, std::min(8.0, std::min(w, h) / 2 - 2));
      add(planes.Box(x0, x1, y1 - wing, y1, base, top), roof, ObjectClass::kBuilding, id);
      add(planes.Box(x0, x1, y0, y0 + wing, base, top), roof, ObjectClass::kBuilding, id);
      add(planes.Box(x0, x0 + wing, y0 + wing, y1 - wing, base, top), roof, ObjectClass::kBuilding, id);
      add(planes.Box(x1 - wing, x1, y0 + wing, y1 - wing, base, top), roof, ObjectClass::kBuilding, id);
      add_roof_corners(x0, x1, y0, y1, top);
      add_roof_corners(x0 + wing, x1 - wing, y0 + wing, y1 - wing, top);
    } else if (kind < o.courtyard_fraction + o.gabled_fraction + o.hipped_fraction) {
      // Pitched roof: ridge along the longer side, pitch 15-35 degrees.
      const bool ridge_x = w >= h;
      const double half_span = (ridge_x ? h : w) / 2, half_len = (ridge_x ? w : h) / 2;
      const double pitch = std::tan(rng.Uniform(15, 35) * kDeg);
      const double rise = pitch * half_span;
      const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
      std::vector<HalfSpace> hs = planes.Box(x0, x1, y0, y1, base, top + rise);
      hs.pop_back();  // the roof planes replace the flat top
      const double ridge_z = top + rise;
      if (ridge_x) {
        hs.push_back(planes.Make({0, pitch, 1}, {cx, cy, ridge_z}));
        hs.push_back(planes.Make({0, -pitch, 1}, {cx, cy, ridge_z}));
      } else {
        hs.push_back(planes.Make({pitch, 0, 1}, {cx, cy, ridge_z}));
        hs.push_back(planes.Make({-pitch, 0, 1}, {cx, cy, ridge_z}));
      }
      const bool hipped = kind >= o.courtyard_fraction + o.gabled_fraction;
      if (hipped) {
        // Hip planes meet the end walls at eave height, with the same pitch.
        const double end_z = top + pitch * half_len;
        if (ridge_x) {
          hs.push_back(planes.Make({pitch, 0, 1}, {cx, cy, end_z}));
          hs.push_back(planes.Make({-pitch, 0, 1}, {cx, cy, end_z}));
        } else {
          hs.push_back(planes.Make({0, pitch, 1}, {cx, cy, end_z}));
          hs.push_back(planes.Make({0, -pitch, 1}, {cx, cy, end_z}));
        }
      }
      add(std::move(hs), roof, ObjectClass::kBuilding, id);
      add_roof_corners(x0, x1, y0, y1, top);  // eave corners
    } else {
      add(planes.Box(x0, x1, y0, y1, base, top), roof, ObjectClass::kBuilding, id);
      add_roof_corners(x0, x1, y0, y1, top);
      // Roof superstructures: stair towers, ventilation, chimneys.
      const int n = (w > 8 && h > 8) ? rng.Int(0, 3) : 0;
      for (int k = 0; k < n; ++k) {
        const double sw = rng.Uniform(1.0, std::min(4.0, w / 3)),
                     sh = rng.Uniform(1.0, std::min(4.0, h / 3));
        const double sx = rng.Uniform(x0 + 1.5, x1 - 1.5 - sw),
                     sy = rng.Uniform(y0 + 1.5, y1 - 1.5 - sh);
        const double stop = top + rng.Uniform(0.8, 3.0);
        add(planes.Box(sx, sx + sw, sy, sy + sh, top - 0.2, stop), Material::kSuperstructure,
            ObjectClass::kBuilding, id);
        add_roof_corners(sx, sx + sw, sy, sy + sh, stop);
      }
    }
  }
  city.buildings = o.buildings;

  // Road markings: dashed centre lines on streets wider than 6 m.
  auto add_dashes = [&](const Interval& street, bool along_gy) {
    if (street.hi - street.lo < 6) return;
    const double c = (street.lo + street.hi) / 2;
    for (double s = -extent; s < extent; s += 6.0) {
      Eigen::Vector2d lo, hi;
      if (along_gy) { lo = {c - 0.075, s}; hi = {c + 0.075, s + 3.0}; }
      else { lo = {s, c - 0.075}; hi = {s + 3.0, c + 0.075}; }
      if (city.IsRoad({along_gy ? c : s + 1.5, along_gy ? s + 1.5 : c}) &&
          inside_scene(lo.x(), hi.x(), lo.y(), hi.y(), 3.0)) {
        // Skip dashes inside crossings, where the other street's band would hide them.
        bool crossing = false;
        for (const Interval& other : along_gy ? city.streets_y : city.streets_x)
          crossing |= (along_gy ? hi.y() : hi.x()) > other.lo && (along_gy ? lo.y() : lo.x()) < other.hi;
        if (crossing) continue;
        city.markings.emplace_back(lo, hi);
        for (double gx : {lo.x(), hi.x()})
          for (double gy : {lo.y(), hi.y()}) {
            const Eigen::Vector2d p = city.FromGrid({gx, gy});
            city.marking_corners.emplace_back(p.x(), p.y(), city.TerrainHeight(p.x(), p.y()));
          }
      }
    }
  };
  for (const Interval& s : city.streets_x) add_dashes(s, true);
  for (const Interval& s : city.streets_y) add_dashes(s, false);

  // Trees: noisy convex blobs on the free lots and along the streets.
  const std::vector<Lot> free_lots(lots.begin() + o.buildings, lots.end());
  for (int t = 0; t < o.trees; ++t) {
    // Random draws over the street grid mostly fall outside the scene: retry a few times.
    Eigen::Vector2d p(-1, -1);
    for (int attempt = 0; attempt < 200; ++attempt) {
      Eigen::Vector2d g;
      if (!free_lots.empty() && rng.Chance(0.6)) {
        const Lot& lot = free_lots[rng.Next() % free_lots.size()];
        g = {rng.Uniform(lot.x0 + 3, lot.x1 - 3), rng.Uniform(lot.y0 + 3, lot.y1 - 3)};
      } else {
        // Along a street edge (sidewalk).
        const bool sx = rng.Chance(0.5);
        const auto& streets = sx ? city.streets_x : city.streets_y;
        const Interval& s = streets[rng.Next() % streets.size()];
        const double across = rng.Chance(0.5) ? s.lo + 1.0 : s.hi - 1.0;
        const double along = rng.Uniform(-extent, extent);
        g = sx ? Eigen::Vector2d(across, along) : Eigen::Vector2d(along, across);
      }
      const Eigen::Vector2d q = city.FromGrid(g);
      if (q.x() >= 5 && q.y() >= 5 && q.x() <= o.width_m - 5 && q.y() <= o.depth_m - 5) {
        p = q;
        break;
      }
    }
    if (p.x() < 0) continue;
    const double r = rng.Uniform(2.0, 4.0);
    const double ground = city.TerrainHeight(p.x(), p.y());
    const Eigen::Vector3d c(p.x(), p.y(), ground + rng.Uniform(2.5, 5.0) + r);
    std::vector<HalfSpace> hs;
    const int faces = 26;
    for (int k = 0; k < faces; ++k) {
      // Fibonacci sphere directions, offsets jittered: a lumpy, convex crown.
      const double zk = 1 - 2 * (k + 0.5) / faces, rk = std::sqrt(1 - zk * zk);
      const double phi = k * M_PI * (3 - std::sqrt(5.0));
      const Eigen::Vector3d n(rk * std::cos(phi), rk * std::sin(phi), zk * 1.15);
      const Eigen::Vector3d nn = n.normalized();
      hs.push_back({nn, nn.dot(c) + r * rng.Uniform(0.85, 1.1)});
    }
    add(std::move(hs), Material::kTree, ObjectClass::kVegetation, 1000 + t, true);
    ++city.trees;
  }

  // Cars: boxes on the streets, aligned with them.
  for (int k = 0; k < o.cars; ++k) {
    double gx0 = 0, gx1 = 0, gy0 = 0, gy1 = 0;
    bool placed = false;
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      const bool sx = rng.Chance(0.5);
      const auto& streets = sx ? city.streets_x : city.streets_y;
      const Interval& s = streets[rng.Next() % streets.size()];
      if (s.hi - s.lo < 4) continue;
      const double lane = rng.Chance(0.5) ? s.lo + 1.4 : s.hi - 1.4;
      const double along = rng.Uniform(-extent, extent);
      const double half_len = 2.2, half_w = 0.9;
      if (sx) { gx0 = lane - half_w; gx1 = lane + half_w; gy0 = along - half_len; gy1 = along + half_len; }
      else { gx0 = along - half_len; gx1 = along + half_len; gy0 = lane - half_w; gy1 = lane + half_w; }
      placed = inside_scene(gx0, gx1, gy0, gy1, 3.0);
    }
    if (!placed) continue;
    const Eigen::Vector2d p = city.FromGrid({(gx0 + gx1) / 2, (gy0 + gy1) / 2});
    const double ground = city.TerrainHeight(p.x(), p.y());
    add(planes.Box(gx0, gx1, gy0, gy1, ground - 0.3, ground + rng.Uniform(1.4, 1.6)),
        Material::kCar, ObjectClass::kCar, 2000 + k);
    ++city.cars;
  }
  city.geometry.Finalize();

  return city;
}

}  // namespace dimkit::sim
