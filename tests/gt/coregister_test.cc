// gt::Coregister on constructed blocks: GCPs seen through the true cameras, the given cameras
// perturbed; the adjustment must bring them back and report what it did.
#include "gt/coregister.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/scene.h"
#include "sim/plane_scene.h"
#include "tests/test_util.h"

namespace dimkit::gt {
namespace {

struct Block {
  Scene scene;
  std::vector<PinholeCamera> truth, given;
  std::vector<GroundPoint> ground;
  std::vector<GcpObservation> obs;
};

// Three nadir images at 200 m, 20 GCPs on ground and roofs up to 60 m; the given cameras are the true ones
// rotated by 0.2 degrees and moved by 0.4 m.
Block MakeBlock() {
  Block b;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> xy(-50, 90), z(0, 60);
  std::normal_distribution<double> noise(0, 0.2);
  for (int k = 0; k < 20; ++k) b.ground.push_back({"g" + std::to_string(k), xy(rng), xy(rng) * 0.6 - 20, z(rng)});
  for (int i = 0; i < 3; ++i) {
    const std::string id = "v" + std::to_string(i);
    b.scene.images.push_back({id, id + ".tif", id + ".json"});
    b.truth.push_back(sim::NadirPinhole(800, 600, 900, 20.0 * i, 200, 0));
    const Eigen::Matrix3d dr = Eigen::AngleAxisd(0.2 * M_PI / 180, Eigen::Vector3d(1, 2, 0.5).normalized())
                                   .toRotationMatrix();
    b.given.push_back(b.truth.back().WithPose(b.truth.back().rotation() * dr,
                                              b.truth.back().center() + Eigen::Vector3d(0.4, -0.3, 0.2)));
    for (const GroundPoint& g : b.ground) {
      Eigen::Vector3d uvd;
      if (!b.truth.back().Project({g.x, g.y, g.z}, &uvd)) continue;
      if (uvd.x() < 0 || uvd.y() < 0 || uvd.x() > 799 || uvd.y() > 599) continue;
      b.obs.push_back({g.id, id, uvd.x() + noise(rng), uvd.y() + noise(rng), 0.3});
    }
  }
  b.scene.gcp_ground = "ground.csv";
  return b;
}

// Largest distance between where two cameras see the ground the GCPs cover (x -50..90,
// y -50..34, z 0..60): beyond it a few GCPs cannot tell a rotation from a shift.
double Gap(const PinholeCamera& a, const PinholeCamera& b) {
  double worst = 0;
  for (double x = -50; x <= 90; x += 20)
    for (double y = -50; y <= 34; y += 12)
      for (double z : {0.0, 30.0, 60.0}) {
        Eigen::Vector3d pa, pb;
        if (!a.Project({x, y, z}, &pa) || !b.Project({x, y, z}, &pb)) return INFINITY;
        if (pa.x() < 0 || pa.y() < 0 || pa.x() > 799 || pa.y() > 599) continue;
        worst = std::max(worst, std::hypot(pa.x() - pb.x(), pa.y() - pb.y()));
      }
  return worst;
}

// Pose priors loose enough for a 0.2 degree, 0.5 m error (the defaults are GNSS/INS grade).
CoregisterOptions Loose() {
  CoregisterOptions o;
  o.prior_rotation_deg = 1;
  o.prior_position_m = 5;
  return o;
}

TEST(Coregister, BringsPerturbedPinholeCamerasBackOnTheirGcps) {
  const Block b = MakeBlock();
  std::vector<const Camera*> cams;
  for (const auto& c : b.given) cams.push_back(&c);
  CoregisterReport report;
  const auto corrected = Coregister(b.scene, cams, b.ground, b.obs, Loose(), &report);
  ASSERT_EQ(corrected.size(), 3u);
  EXPECT_GT(report.rmse_before, 5.0);  // 0.2 degrees at f = 900 is ~3 px, plus the shift
  EXPECT_LT(report.rmse_after, 0.4);   // the 0.2 px noise
  for (size_t i = 0; i < 3; ++i) {
    const auto* p = dynamic_cast<const PinholeCamera*>(corrected[i].get());
    ASSERT_NE(p, nullptr);
    EXPECT_GT(Gap(b.given[i], b.truth[i]), 2.0) << i;
    EXPECT_LT(Gap(*p, b.truth[i]), 0.4) << i << " rmse " << report.images[i].rmse_after << " centre "
                                         << (p->center() - b.truth[i].center()).transpose();
  }
  int flagged = 0;
  for (const auto& r : report.observations) flagged += r.flagged;
  EXPECT_EQ(flagged, 0);
}

TEST(Coregister, FlagsTheOneBadClickAndRefusesUnknownImages) {
  Block b = MakeBlock();
  b.obs[4].u += 25;  // one click 25 px off
  std::vector<const Camera*> cams;
  for (const auto& c : b.given) cams.push_back(&c);
  CoregisterReport report;
  Coregister(b.scene, cams, b.ground, b.obs, Loose(), &report);
  int flagged = 0;
  for (const auto& r : report.observations) flagged += r.flagged;
  EXPECT_EQ(flagged, 1);
  // The others fit to their noise once it is out (the RMSE over all includes the bad click).
  double s2 = 0;
  int n = 0;
  for (const auto& r : report.observations)
    if (!r.flagged && !r.check) s2 += r.du_after * r.du_after + r.dv_after * r.dv_after, ++n;
  ASSERT_GT(n, 20);
  EXPECT_LT(std::sqrt(s2 / n), 0.4);
  b.obs.push_back({"g0", "nowhere", 10, 10, 0.5});
  EXPECT_INPUT_ERROR(Coregister(b.scene, cams, b.ground, b.obs, CoregisterOptions{}, &report), "nowhere");
}

}  // namespace
}  // namespace dimkit::gt
