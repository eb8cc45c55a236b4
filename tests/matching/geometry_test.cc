// Warps and hypotheses: the interpolated grid against exact projection, the homography against
// the cameras, the step rule.
#include <cmath>

#include <gtest/gtest.h>

#include "matching/geometry.h"
#include "sim/pushbroom.h"
#include "sim/plane_scene.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

double WorstGridError(const Camera& ref, const Camera& q, double value, int step) {
  const PairWarp warp(&ref, &q, step);
  EXPECT_EQ(warp.kind(), PairWarp::Kind::kGrid);
  const int w = ref.Width(), h = ref.Height();
  double worst = 0;
  // In tiles, as the sweep calls it: the lattice is fixed to the image.
  for (int y0 = 0; y0 < h; y0 += 37)
    for (int x0 = 0; x0 < w; x0 += 53) {
      const int tw = std::min(53, w - x0), th = std::min(37, h - y0);
      std::vector<float> mu(tw * th), mv(tw * th);
      warp.Map(value, x0, y0, tw, th, mu.data(), mv.data());
      for (int y = 0; y < th; ++y)
        for (int x = 0; x < tw; ++x) {
          double u, v;
          EXPECT_TRUE(warp.Exact(value, x0 + x, y0 + y, &u, &v));
          worst = std::max(worst, std::hypot(mu[y * tw + x] - u, mv[y * tw + x] - v));
        }
    }
  return worst;
}

TEST(PairWarp, DistortedPinholeGridWithinFiveHundredthsOfAPixel) {
  const PinholeCamera ref = sim::NadirPinhole(400, 300, 800, 0, 100, -0.12);
  const PinholeCamera q = sim::NadirPinhole(400, 300, 800, 30, 100, -0.12);
  for (double depth : {70.0, 100.0, 130.0}) EXPECT_LT(WorstGridError(ref, q, depth, 16), 0.05);
}

TEST(PairWarp, RpcGridWithinFiveHundredthsOfAPixel) {
  const Eigen::Vector3d origin(360000, 4830000, 0);
  double res = 0;
  const auto s0 = sim::MakePushbroom(300, 240, 0.5, 600000, 150, {0, 0}, 0.0);
  const auto s1 = sim::MakePushbroom(300, 240, 0.5, 600000, 150, {0, 0}, 0.25);
  const RpcCamera ref(300, 240, sim::FitRpc(s0, origin, "EPSG:32631", 100, 200, &res), "EPSG:32631");
  const RpcCamera q(300, 240, sim::FitRpc(s1, origin, "EPSG:32631", 100, 200, &res), "EPSG:32631");
  for (double height : {110.0, 150.0, 190.0}) EXPECT_LT(WorstGridError(ref, q, height, 16), 0.05);
}

TEST(PairWarp, HomographyEqualsProjection) {
  const PinholeCamera ref = sim::NadirPinhole(200, 150, 500, 0, 100, 0);
  const PinholeCamera q = sim::NadirPinhole(200, 150, 500, 25, 95, 0);
  const PairWarp warp(&ref, &q, 16);
  ASSERT_EQ(warp.kind(), PairWarp::Kind::kHomography);
  std::vector<float> mu(200 * 150), mv(200 * 150);
  warp.Map(87.5, 0, 0, 200, 150, mu.data(), mv.data());
  for (int y = 0; y < 150; y += 7)
    for (int x = 0; x < 200; x += 11) {
      Eigen::Vector3d p;
      ASSERT_TRUE(q.Project(ref.Unproject(x, y, 87.5), &p));
      EXPECT_NEAR(mu[y * 200 + x], p[0], 2e-3);
      EXPECT_NEAR(mv[y * 200 + x], p[1], 2e-3);
    }
}

TEST(Hypotheses, NoQueryPixelMovesMoreThanTheStep) {
  const PinholeCamera ref = sim::NadirPinhole(300, 200, 900, 0, 100, -0.05);
  const PinholeCamera q1 = sim::NadirPinhole(300, 200, 900, 20, 100, -0.05);
  const PinholeCamera q2 = sim::NadirPinhole(300, 200, 900, -35, 100, -0.05);
  HypothesisOptions o;
  o.step_px = 0.75;
  const Hypotheses h = MakeHypotheses(ref, {&q1, &q2}, 60, 140, o);
  EXPECT_NEAR(h.Value(0), 140, 1e-9);
  EXPECT_NEAR(h.Value(h.count - 1), 60, 1e-9);
  double worst = 0, total = 0;
  for (int i = 0; i + 1 < h.count; ++i)
    for (const Camera* q : {static_cast<const Camera*>(&q1), static_cast<const Camera*>(&q2)})
      worst = std::max(worst, MaxPixelMotion(ref, *q, h.Value(i), h.Value(i + 1)));
  total = MaxPixelMotion(ref, q2, 60, 140);
  EXPECT_LE(worst, 0.75 + 1e-6);
  EXPECT_GT(worst, 0.6);  // not needlessly fine
  EXPECT_GE(h.count, total / 0.75);
  EXPECT_INPUT_ERROR(MakeHypotheses(ref, {&q1}, 140, 60, o), "depth range");
}

TEST(ScaleCamera, LevelPixelsMapToFullResolutionCentres) {
  const PinholeCamera cam = sim::NadirPinhole(101, 77, 600, 0, 100, -0.1);
  const auto half = ScaleCamera(cam, 2);
  EXPECT_EQ(half->Width(), 51);
  EXPECT_EQ(half->Height(), 39);
  Eigen::Vector3d p, ph;
  const Eigen::Vector3d X = cam.Unproject(40.3, 20.7, 95);
  ASSERT_TRUE(cam.Project(X, &p));
  ASSERT_TRUE(half->Project(X, &ph));
  EXPECT_NEAR(ph[0], (p[0] + 0.5) / 2 - 0.5, 1e-9);
  EXPECT_NEAR(ph[1], (p[1] + 0.5) / 2 - 0.5, 1e-9);
}

}  // namespace
}  // namespace dimkit::matching
