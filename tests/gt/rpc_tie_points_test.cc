// gt::AdjustRpcOnTiePoints on two simulated pushbroom images (RPCs fitted to the sensors):
// ground points seen through biased RPCs; the solve must find the biases.
#include "gt/rpc_tie_points.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "sim/pushbroom.h"
#include "tests/test_util.h"

namespace dimkit::gt {
namespace {

const Eigen::Vector3d kOrigin(360000, 4830000, 0);

RpcCoefficients Rpc(double pitch) {
  const sim::PushbroomSensor s = sim::MakePushbroom(600, 500, 0.5, 600000, 150, {150, 120}, pitch);
  double residual = 1;
  return sim::FitRpc(s, kOrigin, "EPSG:32631", 100, 220, &residual);
}

TEST(RpcTiePoints, GcpsAndTiesRecoverEachImagesBias) {
  const RpcCoefficients fore = Rpc(0.12), aft = Rpc(-0.12);
  // The true biases (a shift each); the plain RPCs are what the images are given.
  const RpcBias bias_a = {1.3, 0, 0, -0.7, 0, 0}, bias_b = {-0.9, 0, 0, 1.6, 0, 0};
  const RpcCamera true_a(600, 500, fore, "EPSG:32631", bias_a), true_b(600, 500, aft, "EPSG:32631", bias_b);
  const RpcCamera given_a(600, 500, fore, "EPSG:32631"), given_b(600, 500, aft, "EPSG:32631");
  ASSERT_TRUE(RpcImagesOverlap(given_a, given_b));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> xy(40, 260), z(120, 200);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<Track> tracks;
  std::vector<RpcGcpObservation> gcps;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d X = kOrigin + Eigen::Vector3d(xy(rng), xy(rng) * 0.8, z(rng));
    Eigen::Vector3d pa, pb;
    if (!true_a.Project(X, &pa) || !true_b.Project(X, &pb)) continue;
    if (pa.x() < 0 || pa.y() < 0 || pa.x() > 599 || pa.y() > 499 || pb.x() < 0 || pb.y() < 0 || pb.x() > 599 ||
        pb.y() > 499)
      continue;
    if (k < 6) {  // a few GCPs make the biases absolute
      gcps.push_back({0, X, pa.x() + noise(rng), pa.y() + noise(rng), 0.3});
      gcps.push_back({1, X, pb.x() + noise(rng), pb.y() + noise(rng), 0.3});
    }
    tracks.push_back({{0, pa.x() + noise(rng), pa.y() + noise(rng)}, {1, pb.x() + noise(rng), pb.y() + noise(rng)}});
  }
  ASSERT_GT(tracks.size(), 150u);
  const RpcTieResult r = AdjustRpcOnTiePoints({&given_a, &given_b}, {"fore", "aft"}, tracks, gcps, RpcTieOptions{});
  ASSERT_EQ(r.correction.size(), 2u);
  EXPECT_TRUE(r.adjusted[0] && r.adjusted[1]);
  EXPECT_NEAR(r.correction[0][0], bias_a[0], 0.1);
  EXPECT_NEAR(r.correction[0][3], bias_a[3], 0.1);
  EXPECT_NEAR(r.correction[1][0], bias_b[0], 0.1);
  EXPECT_NEAR(r.correction[1][3], bias_b[3], 0.1);
  EXPECT_LT(r.rmse_px, 0.3);
  EXPECT_EQ(r.tracks, int(tracks.size()));
}

TEST(RpcTiePoints, AnImageThatOverlapsNoOtherIsRefused) {
  const RpcCamera a(600, 500, Rpc(0.12), "EPSG:32631");
  const sim::PushbroomSensor far = sim::MakePushbroom(600, 500, 0.5, 600000, 150, {150 + 5000, 120}, 0.0);
  double residual = 1;
  const RpcCamera b(600, 500, sim::FitRpc(far, kOrigin, "EPSG:32631", 100, 220, &residual), "EPSG:32631");
  EXPECT_FALSE(RpcImagesOverlap(a, b));
  EXPECT_INPUT_ERROR(AdjustRpcOnTiePoints({&a, &b}, {"a", "b"}, {}, {}, RpcTieOptions{}), "overlaps no other");
}

}  // namespace
}  // namespace dimkit::gt
