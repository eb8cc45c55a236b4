#include "core/rectification.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace dimkit {
namespace {

PinholeCamera Nadir(double x, double y, double h, const OpenCvDistortion& d = {}) {
  const Eigen::Matrix3d r = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return PinholeCamera(640, 480, 800, 800, 319.5, 239.5, d, r, Eigen::Vector3d(x, y, h));
}

TEST(RectifiedPair, RowsAgreeAndDisparityIsFocalTimesBaselineOverDepth) {
  // A slightly converging, distorted pair 40 m apart along x.
  PinholeCamera a = Nadir(0, 0, 200, {-0.05, 0.01, 0, 0, 0});
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()).toRotationMatrix();
  PinholeCamera b = Nadir(40, 2, 201).WithPose(tilt * Nadir(0, 0, 0).rotation(), {40, 2, 201});
  const RectifiedPair p(a, b);
  ASSERT_TRUE(p.DisparitiesAlongRows());
  EXPECT_NEAR(p.Baseline(), std::hypot(40, 2, 1), 1e-9);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> xy(-30, 70), z(-10, 30);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d X(xy(rng), xy(rng) * 0.6 - 10, z(rng));
    Eigen::Vector3d pa, pb;
    if (!p.ProjectAligned(0, X, &pa) || !p.ProjectAligned(1, X, &pb)) continue;
    EXPECT_NEAR(pa.y(), pb.y(), 1e-6);                                     // one row
    EXPECT_NEAR(pa.z(), pb.z(), 1e-6);                                     // one depth axis
    EXPECT_NEAR(p.DisparitySign() * (pa.x() - pb.x()), p.Focal() * p.Baseline() / pa.z(), 1e-6);
    EXPECT_LT((p.UnprojectAligned(0, pa.x(), pa.y(), pa.z()) - X).norm(), 1e-6);
  }
}

TEST(RectifiedPair, MapsSendAlignedPixelsToTheNativePixelsOfTheSameRay) {
  const PinholeCamera a = Nadir(0, 0, 150), b = Nadir(30, 0, 150);
  const RectifiedPair p(a, b);
  const AlignMaps m = p.Maps(0);
  ASSERT_EQ(m.to_x.Width(), p.Width());
  int checked = 0;
  for (int y = 20; y < p.Height(); y += 37)
    for (int x = 20; x < p.Width(); x += 41) {
      const double nx = m.to_x.At(x, y), ny = m.to_y.At(x, y);
      if (!std::isfinite(nx)) continue;
      // The aligned pixel at depth 150 is a world point; the native camera sees it at (nx, ny).
      Eigen::Vector3d uvd;
      ASSERT_TRUE(a.Project(p.UnprojectAligned(0, x, y, 150), &uvd));
      EXPECT_NEAR(uvd.x(), nx, 1e-3);
      EXPECT_NEAR(uvd.y(), ny, 1e-3);
      ++checked;
    }
  EXPECT_GT(checked, 50);
}

TEST(QuarterTurn, IsUndoneByQuarterUnturn) {
  double xa, ya, x, y;
  QuarterTurn(12, 34, 480, &xa, &ya);
  EXPECT_EQ(xa, 480 - 1 - 34);
  EXPECT_EQ(ya, 12);
  QuarterUnturn(xa, ya, 480, &x, &y);
  EXPECT_EQ(x, 12);
  EXPECT_EQ(y, 34);
}

TEST(BuildAlignMaps, ForwardOutsideTheAlignedImageIsNowhere) {
  // aligned = native shifted by (+5, -3) into a 20 x 10 image.
  const auto fwd = [](double x, double y, double* u, double* v) { *u = x + 5, *v = y - 3; };
  const auto inv = [](double u, double v, double* x, double* y) { *x = u - 5, *y = v + 3; };
  const AlignMaps m = BuildAlignMaps(30, 12, 20, 10, fwd, inv);
  EXPECT_FLOAT_EQ(m.to_x.At(7, 2), 2);
  EXPECT_FLOAT_EQ(m.to_y.At(7, 2), 5);
  EXPECT_FLOAT_EQ(m.from_x.At(2, 5), 7);
  EXPECT_TRUE(std::isnan(m.from_x.At(20, 5)));  // 25 > 19: outside the aligned image
  EXPECT_TRUE(std::isnan(m.from_y.At(2, 1)));   // -2 < 0
}

}  // namespace
}  // namespace dimkit
