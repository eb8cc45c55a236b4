#include "core/lens_fit.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/opencv_lens.h"

namespace dimkit {
namespace {

TEST(FitLensModel, RecoversAnOpenCvModelExactly) {
  OpenCvIntrinsics truth;
  truth.fx = 2400, truth.fy = 2395, truth.cx = 1010.3, truth.cy = 760.8;
  truth.distortion = {-0.11, 0.04, 0.0007, -0.0004, -0.006};
  OpenCvIntrinsics start;
  start.fx = start.fy = 2300, start.cx = 1000, start.cy = 750;
  const LensFit fit = FitLensModel([&](double a, double b) { return truth.Project(a, b); }, 2000, 1500, start);
  EXPECT_EQ(fit.samples, 41 * 31);
  EXPECT_LT(fit.max_residual_px, 1e-6);
  EXPECT_NEAR(fit.model.fx, truth.fx, 1e-4);
  EXPECT_NEAR(fit.model.cy, truth.cy, 1e-4);
  EXPECT_NEAR(fit.model.distortion.k1, truth.distortion.k1, 1e-7);
  EXPECT_NEAR(fit.model.distortion.p2, truth.distortion.p2, 1e-8);
}

TEST(FitLensModel, ReportsHowFarAModelItCannotHoldStays) {
  // Radial distortion about a centre 40 px from the principal point (MicMac's CDist): no OpenCV
  // model holds it exactly; the fit says by how much.
  const double f = 2400, cx = 1000, cy = 750, dx = 1040, dy = 760, k1 = -2e-8;
  auto project = [&](double a, double b) {
    const double u = f * a + cx, v = f * b + cy;
    const double r2 = (u - dx) * (u - dx) + (v - dy) * (v - dy);
    return Eigen::Vector2d(dx + (u - dx) * (1 + k1 * r2), dy + (v - dy) * (1 + k1 * r2));
  };
  OpenCvIntrinsics start;
  start.fx = start.fy = f, start.cx = cx, start.cy = cy;
  const LensFit fit = FitLensModel(project, 2000, 1500, start);
  EXPECT_GT(fit.max_residual_px, 1e-3);
  EXPECT_LT(fit.max_residual_px, 2.0);
  EXPECT_LE(fit.rms_residual_px, fit.max_residual_px);
}

TEST(OpenCvDistort, MatchesItsJacobianByFiniteDifferences) {
  const std::array<double, 8> c = {-0.2, 0.05, 0.001, -0.002, 0.01, 0, 0, 0};
  for (double a : {-0.4, 0.0, 0.13}) {
    for (double b : {-0.3, 0.07, 0.35}) {
      const Eigen::Matrix2d J = OpenCvJacobian(c, a, b);
      const double h = 1e-6;
      double a1, b1, a0, b0;
      OpenCvDistort(c, a + h, b, &a1, &b1);
      OpenCvDistort(c, a - h, b, &a0, &b0);
      EXPECT_NEAR(J(0, 0), (a1 - a0) / (2 * h), 1e-7);
      EXPECT_NEAR(J(1, 0), (b1 - b0) / (2 * h), 1e-7);
      OpenCvDistort(c, a, b + h, &a1, &b1);
      OpenCvDistort(c, a, b - h, &a0, &b0);
      EXPECT_NEAR(J(0, 1), (a1 - a0) / (2 * h), 1e-7);
      EXPECT_NEAR(J(1, 1), (b1 - b0) / (2 * h), 1e-7);
    }
  }
}

}  // namespace
}  // namespace dimkit
