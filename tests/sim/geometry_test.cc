#include "sim/geometry.h"

#include <gtest/gtest.h>

#include "sim/city.h"
#include "sim/random.h"

namespace dimkit::sim {
namespace {

Primitive Box(Eigen::Vector3d lo, Eigen::Vector3d hi) {
  Primitive p;
  p.planes = {{{1, 0, 0}, hi.x()}, {{-1, 0, 0}, -lo.x()}, {{0, 1, 0}, hi.y()},
              {{0, -1, 0}, -lo.y()}, {{0, 0, 1}, hi.z()}, {{0, 0, -1}, -lo.z()}};
  p.ComputeBounds(lo - Eigen::Vector3d::Constant(10), hi + Eigen::Vector3d::Constant(10));
  return p;
}

TEST(CityGeometry, BoxHitIsExact) {
  CityGeometry g;
  g.Add(Box({0, 0, 0}, {10, 10, 5}));
  g.Finalize();
  const Hit h = g.Cast({3, 4, 100}, {0, 0, -1});
  ASSERT_TRUE(h.valid());
  EXPECT_DOUBLE_EQ(h.t, 95);
  EXPECT_EQ(h.normal, Eigen::Vector3d(0, 0, 1));
  const Hit side = g.Cast({-5, 5, 2}, {1, 0, 0});
  EXPECT_DOUBLE_EQ(side.t, 5);
  EXPECT_EQ(side.normal, Eigen::Vector3d(-1, 0, 0));
  EXPECT_FALSE(g.Cast({20, 5, 2}, {1, 0, 0}).valid());
  EXPECT_FALSE(g.Cast({3, 4, 100}, {0, 0, -1}, 1e-6, 90).valid());  // t_max respected
}

// The grid walk must find exactly what a brute-force loop over all primitives finds.
TEST(CityGeometry, GridCastEqualsBruteForceOnACity) {
  SynthOptions o;
  o.city.width_m = 100;
  o.city.depth_m = 90;
  o.city.buildings = 12;
  o.cameras.width = 200;
  o.cameras.height = 150;
  const CityModel city = GenerateCity(o);
  const auto& prims = city.geometry.Primitives();
  Rng rng(5);
  int hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d origin(rng.Uniform(-20, 120), rng.Uniform(-20, 110),
                                 o.ground_height_m + rng.Uniform(-5, 200));
    Eigen::Vector3d dir(rng.Normal(), rng.Normal(), rng.Normal() - 1.5);
    dir.normalize();
    const Hit fast = city.geometry.Cast(origin, dir);
    double best = 1e30;
    int best_id = -1;
    for (size_t k = 0; k < prims.size(); ++k) {
      double t;
      Eigen::Vector3d n;
      if (CityGeometry::Intersect(prims[k], origin, dir, 1e-6, best, &t, &n)) {
        best = t;
        best_id = static_cast<int>(k);
      }
    }
    ASSERT_EQ(fast.valid(), best_id >= 0) << i;
    if (best_id >= 0) {
      ++hits;
      EXPECT_NEAR(fast.t, best, 1e-9) << i;
    }
  }
  EXPECT_GT(hits, 3000);  // the sample really exercises the city
}

}  // namespace
}  // namespace dimkit::sim
