#include "core/camera.h"

#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "tests/test_util.h"

namespace dimkit {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

TEST(PinholeCamera, MatchesOpenCvProjectPoints) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> k(-0.2, 0.2), p(-0.01, 0.01), off(-200, 200);
  for (int trial = 0; trial < 50; ++trial) {
    OpenCvDistortion d{k(rng), k(rng) * 0.3, p(rng), p(rng), k(rng) * 0.1};
    // Both sides use the rotation OpenCV rebuilds from rvec, so that only the projection
    // model is compared.
    cv::Mat rvec, Rcv;
    cv::eigen2cv(RandomRotation(rng), Rcv);
    cv::Rodrigues(Rcv, rvec);
    cv::Rodrigues(rvec, Rcv);
    Eigen::Matrix3d R;
    cv::cv2eigen(Rcv, R);
    // Large projected coordinates, as aerial scenes have.
    const Eigen::Vector3d C(6.0e5 + off(rng), 6.8e6 + off(rng), 500 + off(rng));
    PinholeCamera cam(4000, 3000, 3500 + off(rng), 3500 + off(rng), 1999.5, 1499.5, d, R, C);

    std::vector<cv::Point3d> pts;
    std::vector<Eigen::Vector3d> world;
    std::uniform_real_distribution<double> a(-0.35, 0.35), depth(50, 800);
    for (int i = 0; i < 200; ++i) {
      const double z = depth(rng);
      const Eigen::Vector3d X = R.transpose() * Eigen::Vector3d(a(rng) * z, a(rng) * z, z) + C;
      world.push_back(X);
      // OpenCV gets X - C with t = 0: its x_cam = R X + t would cancel 6.8e6 against -6.8e6
      // and lose ~1e-9 relative, which is the reference's error, not ours.
      const Eigen::Vector3d local = X - C;
      pts.emplace_back(local.x(), local.y(), local.z());
    }
    cv::Mat tvec = cv::Mat::zeros(3, 1, CV_64F);
    cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
    cv::Mat dist = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(pts, rvec, tvec, K, dist, expected);
    for (size_t i = 0; i < world.size(); ++i) {
      Eigen::Vector3d uvd;
      ASSERT_TRUE(cam.Project(world[i], &uvd));
      // Relative error: OpenCV's Rodrigues round trip costs ~1e-12 relative.
      EXPECT_NEAR(uvd.x(), expected[i].x, 1e-9 * std::abs(expected[i].x) + 1e-9);
      EXPECT_NEAR(uvd.y(), expected[i].y, 1e-9 * std::abs(expected[i].y) + 1e-9);
    }
  }
}

TEST(PinholeCamera, UnprojectInvertsProject) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0, 1);
  OpenCvDistortion d{-0.12, 0.05, 0.001, -0.0015, -0.01};
  const Eigen::Matrix3d R = RandomRotation(rng);
  const Eigen::Vector3d C(612345.25, 6812345.75, 950.0);
  PinholeCamera cam(6000, 4000, 5000, 5000, 2999.5, 1999.5, d, R, C);
  for (int i = 0; i < 2000; ++i) {
    const double u = u01(rng) * 5999, v = u01(rng) * 3999, z = 100 + u01(rng) * 900;
    const Eigen::Vector3d X = cam.Unproject(u, v, z);
    Eigen::Vector3d back;
    ASSERT_TRUE(cam.Project(X, &back));
    EXPECT_NEAR(back.x(), u, 1e-7);
    EXPECT_NEAR(back.y(), v, 1e-7);
    EXPECT_NEAR(back.z(), z, 1e-7);
    const Eigen::Vector3d X2 = cam.Unproject(back.x(), back.y(), back.z());
    EXPECT_LT((X2 - X).norm(), 1e-6);  // metres, at 1e6-1e7 m coordinates
  }
}

TEST(PinholeCamera, FormatsMdConventions) {
  // Nadir camera of formats.md's example: R flips y and z, so +z looks down.
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  PinholeCamera cam(1000, 800, 2000, 2000, 499.5, 399.5, {}, R, {1000, 2000, 500});
  Eigen::Vector3d uvd;
  ASSERT_TRUE(cam.Project({1000, 2000, 0}, &uvd));
  EXPECT_DOUBLE_EQ(uvd.x(), 499.5);  // principal point = centre of the image
  EXPECT_DOUBLE_EQ(uvd.y(), 399.5);
  EXPECT_DOUBLE_EQ(uvd.z(), 500);    // depth = z, metres
  ASSERT_TRUE(cam.Project({1001, 2000, 0}, &uvd));
  EXPECT_DOUBLE_EQ(uvd.x(), 503.5);  // world +x -> image right
  ASSERT_TRUE(cam.Project({1000, 2001, 0}, &uvd));
  EXPECT_DOUBLE_EQ(uvd.y(), 395.5);  // world +y (north) -> image up
  EXPECT_FALSE(cam.Project({1000, 2000, 600}, &uvd));  // behind
}

TEST(PinholeCamera, BatchEqualsSingle) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-300, 300);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  PinholeCamera cam(800, 600, 1500, 1500, 399.5, 299.5, {0.01, 0, 0, 0, 0}, R, {0, 0, 200});
  const size_t n = 50000;  // above the parallel grain
  std::vector<double> xyz(3 * n), uvd(3 * n);
  for (auto& v : xyz) v = a(rng);
  cam.ProjectBatch(xyz.data(), n, uvd.data());
  size_t behind = 0;
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d single;
    const bool ok = cam.Project({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}, &single);
    if (!ok) {
      EXPECT_TRUE(std::isnan(uvd[3 * i]));
      ++behind;
      continue;
    }
    EXPECT_EQ(uvd[3 * i], single.x());
    EXPECT_EQ(uvd[3 * i + 2], single.z());
  }
  EXPECT_GT(behind, 0u);  // the sample does straddle the camera plane
}

TEST(PinholeCamera, RejectsBadIntrinsics) {
  EXPECT_INPUT_ERROR(PinholeCamera(0, 10, 1, 1, 0, 0, {}, Eigen::Matrix3d::Identity(), {0, 0, 0}),
                     "size");
  EXPECT_INPUT_ERROR(PinholeCamera(10, 10, -1, 1, 0, 0, {}, Eigen::Matrix3d::Identity(), {0, 0, 0}),
                     "fx");
}

}  // namespace
}  // namespace dimkit
