#include "sim/pushbroom.h"

#include <gtest/gtest.h>

#include "core/camera.h"

namespace dimkit::sim {
namespace {

TEST(Pushbroom, ProjectInvertsTheRays) {
  const PushbroomSensor s = MakePushbroom(500, 400, 0.3, 600000, 150, {100, 80}, 0.1);
  for (double u : {0.0, 123.4, 499.0})
    for (double v : {0.0, 250.5, 399.0})
      for (double h : {140.0, 200.0}) {
        Eigen::Vector3d o, d;
        s.Ray(u, v, &o, &d);
        const Eigen::Vector3d X = o + d * ((h - o.z()) / d.z());
        double pu, pv;
        ASSERT_TRUE(s.Project(X, &pu, &pv));
        EXPECT_NEAR(pu, u, 1e-6);
        EXPECT_NEAR(pv, v, 1e-6);
      }
}

// The fitted RPC, read by RpcCamera (GDAL's transformer + PROJ), reproduces the sensor.
TEST(Pushbroom, FittedRpcMatchesTheSensorThroughGdal) {
  const PushbroomSensor s = MakePushbroom(600, 500, 0.3, 600000, 150, {150, 120}, -0.08);
  const Eigen::Vector3d origin(360000, 4830000, 0);
  double residual = 1;
  const RpcCoefficients rpc = FitRpc(s, origin, "EPSG:32631", 130, 210, &residual);
  EXPECT_LT(residual, 0.01);  // the bound on the fit
  const RpcCamera cam(600, 500, rpc, "EPSG:32631");
  double worst = 0;
  for (double u = 5; u < 600; u += 97)
    for (double v = 5; v < 500; v += 83)
      for (double h : {135.0, 170.0, 205.0}) {
        Eigen::Vector3d o, d;
        s.Ray(u, v, &o, &d);
        const Eigen::Vector3d X = o + d * ((h - o.z()) / d.z()) + origin;
        Eigen::Vector3d uvh;
        ASSERT_TRUE(cam.Project(X, &uvh));
        worst = std::max(worst, std::hypot(uvh.x() - u, uvh.y() - v));
        EXPECT_NEAR(uvh.z(), h, 0.01);  // ellipsoidal height (UTM on WGS84: no vertical shift)
      }
  EXPECT_LT(worst, 0.01);
}

}  // namespace
}  // namespace dimkit::sim
