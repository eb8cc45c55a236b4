#include "gt/reproject.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/point_cloud.h"
#include "sim/plane_scene.h"

namespace dimkit::gt {
namespace {

TEST(Reproject, KeepsPointsInFrontAndInsideWithTheirDepthAndRange) {
  // 200 x 150 px at f = 300 from 100 m: the image spans +-33 m east and +-25 m north.
  const PinholeCamera cam = sim::NadirPinhole(200, 150, 300, 0, 100, 0);
  PointCloud cloud;
  for (int y = -40; y <= 40; y += 2)
    for (int x = -50; x <= 50; x += 2) cloud.PushBack(x + 0.3, y - 0.2, 0.1 * x, 2, 1, 1, 0);
  cloud.PushBack(1, 1, 150, 2, 1, 1, 0);   // above the camera: behind it
  cloud.PushBack(2, 2, 5, 7, 1, 1, 0);     // class 7: noise
  cloud.PushBack(3, -3, 4, 18, 1, 1, 0);   // class 18: high noise
  MemoryPointStream stream(&cloud);
  ReprojectStats st;
  const ProjectedPoints p = Reproject(&stream, cam, ReprojectOptions{}, &st, /*keep_xyz=*/true);
  EXPECT_EQ(st.read, cloud.Size());
  EXPECT_EQ(st.dropped_class, 2u);
  EXPECT_EQ(st.projected, p.Size());
  EXPECT_EQ(st.read, st.dropped_class + st.behind_or_outside + st.outliers + st.projected);
  ASSERT_EQ(p.xyz.size(), 3 * p.Size());
  size_t inside = 0;
  const double margin = ReprojectOptions().margin_px;
  for (size_t i = 0; i < p.Size(); ++i) {
    const Eigen::Vector3d X(p.xyz[3 * i], p.xyz[3 * i + 1], p.xyz[3 * i + 2]);
    Eigen::Vector3d uvd;
    ASSERT_TRUE(cam.Project(X, &uvd));
    EXPECT_NEAR(p.u[i], uvd.x(), 1e-3);
    EXPECT_NEAR(p.v[i], uvd.y(), 1e-3);
    EXPECT_NEAR(p.value[i], uvd.z(), 1e-4);
    EXPECT_NEAR(p.range[i], (X - cam.center()).norm(), 1e-4);
    EXPECT_GE(p.u[i], -margin - 0.5);
    EXPECT_LE(p.u[i], cam.Width() - 1 + margin + 0.5);
    inside += p.u[i] >= 0 && p.u[i] <= cam.Width() - 1 && p.v[i] >= 0 && p.v[i] <= cam.Height() - 1;
  }
  // Every grid point the image sees is kept, with the margin's ring around them.
  size_t expected_inside = 0;
  for (size_t i = 0; i + 3 < cloud.Size(); ++i) {
    Eigen::Vector3d uvd;
    if (cam.Project({cloud.x[i], cloud.y[i], cloud.z[i]}, &uvd) && uvd.x() >= 0 && uvd.x() <= cam.Width() - 1 &&
        uvd.y() >= 0 && uvd.y() <= cam.Height() - 1)
      ++expected_inside;
  }
  EXPECT_EQ(inside, expected_inside);
  EXPECT_GT(p.Size(), inside);
  EXPECT_GT(st.behind_or_outside, 0u);
}

TEST(StatisticalOutliers, DropsAnIsolatedPointOnly) {
  std::vector<double> xyz;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) xyz.insert(xyz.end(), {double(x), double(y), 0.0});
  xyz.insert(xyz.end(), {10.0, 10.0, 30.0});  // a bird above the grid
  const std::vector<uint8_t> keep = StatisticalOutliers(xyz, 8, 3.0);
  ASSERT_EQ(keep.size(), 401u);
  EXPECT_EQ(keep.back(), 0);
  size_t kept = 0;
  for (size_t i = 0; i < 400; ++i) kept += keep[i] != 0;
  EXPECT_EQ(kept, 400u);
}

}  // namespace
}  // namespace dimkit::gt
