#include "sim/lidar_sim.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "sim/random.h"
#include "sim/render.h"

namespace dimkit::sim {

SimulatedLidar SimulateLidar(const CityModel& city, const SynthOptions& options,
                             const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const LidarSynthOptions& o = options.lidar;
  const double H = o.altitude_m;
  const double z_flight = options.ground_height_m + H;
  const int lines = 2 * o.strips_per_direction;
  // Every strip's swath covers the scene (checked below), so each of the `lines` strips adds
  // density / lines; pulses are spaced evenly along and across track on the ground.
  const double spacing = 1.0 / std::sqrt(o.density / lines);
  const double half_swath = H * std::tan(o.scan_angle_deg * M_PI / 180);
  const double margin = 2.0;

  struct Pulse {
    Eigen::Vector3d origin, dir;
  };
  std::vector<Pulse> pulses;
  for (int direction = 0; direction < 2; ++direction) {
    // direction 0: flight along x, scan across y; 1: along y, scan across x.
    const double along_len = direction == 0 ? city.width : city.depth;
    const double across_len = direction == 0 ? city.depth : city.width;
    for (int s = 0; s < o.strips_per_direction; ++s) {
      const double line_pos = across_len * (s + 0.5) / o.strips_per_direction;
      for (double a = -margin; a <= along_len + margin; a += spacing) {
        for (double c = -half_swath; c <= half_swath; c += spacing) {
          const double ground_across = line_pos + c;
          if (ground_across < -margin || ground_across > across_len + margin) continue;
          const uint64_t id = pulses.size();
          // Small jitter: real pulses do not land on a perfect grid.
          const double ja = 0.2 * spacing * (ToUnit(Hash(options.seed, 0x11DA, id)) - 0.5);
          const double jc = 0.2 * spacing * (ToUnit(Hash(options.seed, 0x11DB, id)) - 0.5);
          Eigen::Vector3d origin, target;
          if (direction == 0) {
            origin = {a + ja, line_pos, z_flight};
            target = {a + ja, ground_across + jc, options.ground_height_m};
          } else {
            origin = {line_pos, a + ja, z_flight};
            target = {ground_across + jc, a + ja, options.ground_height_m};
          }
          if (target.x() < lo.x() || target.y() < lo.y() || target.x() > hi.x() ||
              target.y() > hi.y())
            continue;
          pulses.push_back({origin, (target - origin).normalized()});
        }
      }
    }
  }

  const size_t n = pulses.size();
  std::vector<double> t_hit(n, -1);
  std::vector<int> prim(n, -1);
  std::vector<Eigen::Vector3d> normal(n);
  const auto& prims = city.geometry.Primitives();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const Pulse& p = pulses[i];
      // A pulse passes a given crown with probability tree_transmission (decided per pulse and
      // crown, so the result does not depend on the traversal order).
      auto skip = [&](int id) {
        return prims[id].semi_transparent &&
               ToUnit(Hash(options.seed, 0x7EE5, i, static_cast<uint64_t>(id))) < o.tree_transmission;
      };
      const Hit hit = city.geometry.Cast(p.origin, p.dir, 1e-6, 1e30, skip);
      if (!hit.valid()) continue;
      t_hit[i] = hit.t;
      prim[i] = hit.primitive;
      normal[i] = hit.normal;
    }
  });

  SimulatedLidar out;
  out.pulses = n;
  out.cloud.Reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (prim[i] < 0) continue;
    const Pulse& p = pulses[i];
    const Eigen::Vector3d truth = p.origin + p.dir * t_hit[i];
    const double noisy_t = t_hit[i] + o.range_noise_m * HashNormal(Hash(options.seed, 0x4A7E, i));
    const Eigen::Vector3d x = p.origin + p.dir * noisy_t;
    const Primitive& q = prims[prim[i]];
    const double albedo = Albedo(city, q, truth, normal[i], options.seed);
    out.cloud.PushBack(x.x(), x.y(), x.z(), static_cast<uint8_t>(q.object_class), 1, 1,
                       static_cast<uint16_t>(std::clamp(albedo * 50000, 0.0, 65535.0)));
    out.true_points.push_back(truth);
    out.primitive.push_back(prim[i]);
    out.normals.push_back(normal[i]);
  }
  // Isolated outliers (birds, multipath): far above or below the surface, class 7.
  Rng rng(Hash(options.seed, 0x0D7E));
  const size_t outliers = static_cast<size_t>(std::llround(o.noise_fraction * out.cloud.Size()));
  for (size_t k = 0; k < outliers; ++k) {
    const double x = rng.Uniform(lo.x(), hi.x()), y = rng.Uniform(lo.y(), hi.y());
    const double z = city.TerrainHeight(x, y) + (rng.Chance(0.5) ? rng.Uniform(50, 120)
                                                                  : -rng.Uniform(5, 30));
    out.cloud.PushBack(x, y, z, 7, 1, 1, 0);
    out.true_points.emplace_back(x, y, z);
    out.primitive.push_back(-1);
    out.normals.emplace_back(0, 0, 1);
  }
  out.outliers = outliers;
  return out;
}

}  // namespace dimkit::sim
