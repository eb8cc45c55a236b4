#include "core/view_geometry.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/camera.h"

namespace dimkit {
namespace {

// A nadir camera at height h above (x, y, 0): x right = east, y down = south, z = down.
PinholeCamera Nadir(double x, double y, double h) {
  const Eigen::Matrix3d r = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return PinholeCamera(1000, 800, 1200, 1200, 499.5, 399.5, {}, r, Eigen::Vector3d(x, y, h));
}

TEST(LineOfSight, GivesThePointSeenAndAUnitDirectionAway) {
  const PinholeCamera c = Nadir(10, 20, 300);
  Eigen::Vector3d p, d;
  ASSERT_TRUE(LineOfSight(c, 700, 100, 250, &p, &d));
  Eigen::Vector3d uvd;
  ASSERT_TRUE(c.Project(p, &uvd));
  EXPECT_NEAR(uvd.x(), 700, 1e-9);
  EXPECT_NEAR(uvd.y(), 100, 1e-9);
  EXPECT_NEAR(uvd.z(), 250, 1e-9);  // z-depth
  EXPECT_NEAR(d.norm(), 1, 1e-12);
  EXPECT_NEAR(d.dot((p - c.center()).normalized()), 1, 1e-12);  // towards larger depths
}

TEST(BaseToHeight, IsBaselineOverDistanceForASymmetricPair) {
  // Two nadir cameras 60 m apart at 300 m: at the ground point midway, the lines of sight meet
  // at an angle whose 2 tan(angle / 2) is B / H exactly.
  const PinholeCamera a = Nadir(-30, 0, 300), b = Nadir(30, 0, 300);
  Eigen::Vector3d uvd;
  ASSERT_TRUE(a.Project({0, 0, 0}, &uvd));
  const std::optional<double> bh = BaseToHeight(a, b, uvd.x(), uvd.y(), uvd.z());
  ASSERT_TRUE(bh.has_value());
  EXPECT_NEAR(*bh, 60.0 / 300.0, 1e-9);
  EXPECT_NEAR(*BaseToHeight(a, a, uvd.x(), uvd.y(), uvd.z()), 0, 1e-12);
  // A point behind the query: no B/H.
  const PinholeCamera up(1000, 800, 1200, 1200, 499.5, 399.5, {}, Eigen::Matrix3d::Identity(), {0, 0, 600});
  EXPECT_FALSE(BaseToHeight(a, up, uvd.x(), uvd.y(), uvd.z()).has_value());
}

TEST(ViewRejection, OverlapFirstThenTheBhWindow) {
  EXPECT_EQ(ViewRejection(0.8, 0.3, 0.2, 0.05, 0.6), "");
  EXPECT_NE(ViewRejection(0.1, 0.01, 0.2, 0.05, 0.6).find("overlap"), std::string::npos);
  EXPECT_NE(ViewRejection(0.8, 0.01, 0.2, 0.05, 0.6).find("B/H"), std::string::npos);
  EXPECT_NE(ViewRejection(0.8, 0.9, 0.2, 0.05, 0.6).find("B/H"), std::string::npos);
}

TEST(ViewScore, GrowsWithOverlapAndPeaksAtABhOfPointThree) {
  EXPECT_GT(ViewScore(0.9, 0.3), ViewScore(0.5, 0.3));
  EXPECT_GT(ViewScore(0.8, 0.3), ViewScore(0.8, 0.15));
  EXPECT_GT(ViewScore(0.8, 0.3), ViewScore(0.8, 0.5));
}

}  // namespace
}  // namespace dimkit
