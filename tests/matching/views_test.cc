#include "matching/views.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/point_cloud.h"
#include "core/terrain.h"
#include "core/radiometry.h"
#include "sim/plane_scene.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

TEST(ChooseViews, KeepsTheWindowRanksByOverlapAndBhAndSaysWhyNot) {
  // A reference and queries along x at 400 m: 0 m (B/H 0), 40 (0.1), 120 (0.3), 200 (0.5), 320
  // (0.8, beyond the window), 2000 (no overlap).
  const PinholeCamera ref = sim::NadirPinhole(400, 300, 500, 0, 400, 0);
  std::vector<PinholeCamera> q;
  for (double x : {0.0, 40.0, 120.0, 200.0, 320.0, 2000.0}) q.push_back(sim::NadirPinhole(400, 300, 500, x, 400, 0));
  std::vector<const Camera*> others;
  for (const auto& c : q) others.push_back(&c);
  ViewSelectionOptions o;
  o.count = 2;
  const std::vector<ViewCandidate> v = ChooseViews(ref, others, 400, o);
  ASSERT_EQ(v.size(), 6u);
  ASSERT_TRUE(v[0].chosen && v[1].chosen);
  // Footprints 320 m wide: x = 40 overlaps 0.875 at B/H 0.1 (score 0.73), x = 120 0.625 at 0.3
  // (0.625), x = 200 0.375 at 0.5 (0.31, qualified but not among the 2 best).
  EXPECT_EQ(v[0].index, 1);
  EXPECT_EQ(v[1].index, 2);
  EXPECT_NEAR(v[1].base_to_height, 0.3, 0.01);
  EXPECT_NEAR(v[1].overlap, 0.625, 0.07);
  for (size_t k = 2; k < v.size(); ++k) {
    EXPECT_FALSE(v[k].chosen);
    EXPECT_FALSE(v[k].reason.empty()) << v[k].index;
  }
  const ViewCandidate far = Describe(ref, q[5], 400);
  EXPECT_EQ(far.overlap, 0);
  const ViewCandidate same = Describe(ref, q[0], 400);
  EXPECT_NEAR(same.overlap, 1, 1e-9);
  EXPECT_NEAR(same.base_to_height, 0, 1e-9);
}

TEST(RobustCloudBox, LeavesOutliersAndNoiseClasses) {
  PointCloud cloud;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> xy(0, 100), z(10, 30);
  for (int i = 0; i < 20000; ++i) cloud.PushBack(xy(rng), xy(rng), z(rng), 2, 1, 1, 0);
  for (int i = 0; i < 10; ++i) cloud.PushBack(50, 50, 900, 1, 1, 1, 0);  // birds: above the 99.9th
  cloud.PushBack(50, 50, -500, 7, 1, 1, 0);                            // class 7: noise
  MemoryPointStream s(&cloud);
  const auto box = RobustCloudBox(&s);
  ASSERT_TRUE(box.has_value());
  EXPECT_LT(box->second.z(), 32);  // 30 + 5 % of the span, not 900
  EXPECT_GT(box->first.z(), 8);    // not -500
  EXPECT_LT(box->first.x(), 1);
  EXPECT_GT(box->second.x(), 99);
  PointCloud empty;
  MemoryPointStream e(&empty);
  EXPECT_FALSE(RobustCloudBox(&e).has_value());
}

class FlatTerrain : public Terrain {
 public:
  explicit FlatTerrain(double h) : h_(h) {}
  std::optional<double> HeightAt(double x, double) const override {
    return x < 1000 ? std::optional<double>(h_) : std::nullopt;
  }
  std::string Describe() const override { return "flat"; }
  std::string Path() const override { return "flat.tif"; }

 private:
  double h_;
};

TEST(ValueRanges, FromABoxAndFromATerrain) {
  const PinholeCamera ref = sim::NadirPinhole(400, 300, 500, 0, 400, 0);
  // Ground between z = 0 and 50 under a camera at 400 m: depths 350-400, widened by 2 %.
  const auto r = ValueRangeFromBox(ref, Eigen::Vector3d(-500, -500, 0), Eigen::Vector3d(500, 500, 50));
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->first, 350 - 0.02 * 50, 1.5);
  EXPECT_NEAR(r->second, 400 + 0.02 * 50, 1.5);
  const auto t = ValueRangeFromTerrain(ref, FlatTerrain(20), 5);
  EXPECT_NEAR(t.first, 380 - 5, 1e-6);
  EXPECT_NEAR(t.second, 380 + 5, 1e-6);
  const PinholeCamera off = sim::NadirPinhole(400, 300, 500, 5000, 400, 0);  // beyond the DEM
  EXPECT_INPUT_ERROR(ValueRangeFromTerrain(off, FlatTerrain(20), 5), "flat.tif");
}

TEST(ValueRanges, FromSiftMatchesOnATexturedPlane) {
  const PinholeCamera a = sim::NadirPinhole(320, 240, 400, 0, 300, 0), b = sim::NadirPinhole(320, 240, 400, 60, 300, 0);
  const Image8 ia = ToImage8(sim::RenderPinholePlane(a, 0.5)), ib = ToImage8(sim::RenderPinholePlane(b, 0.5));
  int matches = 0;
  const auto r = ValueRangeFromMatches({&ia, &a}, {{&ib, &b}}, "plane", &matches);
  EXPECT_GE(matches, 20);
  // The plane is at depth 300: the range holds it, widened as the header says (>= 15 % of it).
  EXPECT_LT(r.first, 300 * 0.9);
  EXPECT_GT(r.second, 300 * 1.1);
  EXPECT_GT(r.first, 0);
}

}  // namespace
}  // namespace dimkit::matching
