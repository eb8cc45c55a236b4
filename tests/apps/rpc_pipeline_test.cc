// Satellite-like scenes end to end: synth with RPC cameras, GT height maps, RPC bias correction.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
using testing::RunCli;

std::string SmallRpcScene(const testing::ScratchDir& dir, const std::string& misregistration = R"({ "rotation_deg": 0, "position_m": 0.9 })",
                          const std::string& gcp = R"({ "count": 12 })") {
  std::ofstream(dir.Path("rpc.json")) << R"({
    "name": "small-rpc", "crs": "EPSG:32631", "origin_x": 360000, "origin_y": 4830000,
    "city": { "width_m": 160, "depth_m": 130, "buildings": 12, "trees": 8, "cars": 6,
              "block_min_m": 14, "block_max_m": 24 },
    "cameras": { "model": "rpc", "views": 3, "strips": 1, "gsd_m": 0.3, "width": 300, "height": 240,
                 "flying_height_m": 600000, "base_to_height": 0.15 },
    "render": { "supersampling": 1 },
    "lidar": { "density": 6 },
    "misregistration": )" + misregistration + R"(,
    "gcp": )" + gcp + R"( })";
  const std::string out = dir.Path("scene");
  EXPECT_EQ(RunCli({"synth", "--out", out, "--config", dir.Path("rpc.json")}).code, 0);
  return out;
}

TEST(RpcPipeline, GtHeightMapsAgainstTruth) {
  testing::ScratchDir dir;
  const std::string scene = SmallRpcScene(dir);
  const Scene s = io::ReadScene(scene + "/scene.json");
  EXPECT_EQ(io::ReadCamera(s.images[0].camera_path, s.crs)->Model(), "rpc");
  const auto meta = io::ReadJsonFile(scene + "/synth.json");
  EXPECT_LT(meta["stats"]["rpc_fit_max_residual_px"].get<double>(), 0.01);
  const auto r = RunCli({"gt", scene + "/truth/scene.json", "--out", dir.Path("gt"), "--report"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rep = io::ReadJsonFile(dir.Path("gt/report.json"));
  for (auto it = rep.begin(); it != rep.end(); ++it) {
    SCOPED_TRACE(it.key());
    EXPECT_EQ((*it)["view"], "rpc");
    EXPECT_GE((*it)["hidden_removed_pct"].get<double>(), 90);
    EXPECT_GE((*it)["visible_kept_pct"].get<double>(), 95);
    EXPECT_LE((*it)["dense"]["nmad_m"].get<double>(), 0.03);
    EXPECT_GE((*it)["dense"]["coverage_of_lidar_seen_pct"].get<double>(), 85);
  }
  // The values are heights: within the scene's height range.
  const RasterF h = io::ReadFloatRaster(dir.Path("gt/v01/depth.tif"));
  for (float v : h.Vector())
    if (IsValid(v)) {
      ASSERT_GT(v, 100);
      ASSERT_LT(v, 250);
    }
}

TEST(RpcPipeline, CoregistrationRecoversTheBias) {
  testing::ScratchDir dir;
  const std::string scene = SmallRpcScene(dir);
  const auto r = RunCli({"coregister", scene + "/scene.json", "--out", dir.Path("c/scene.json"), "--report", dir.Path("c")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rep = io::ReadJsonFile(dir.Path("c/coregister.json"));
  EXPECT_GT(rep["rmse_before_px"].get<double>(), 1.0);  // 0.9 m at 0.3 m GSD
  EXPECT_LT(rep["rmse_after_px"].get<double>(), 0.6);   // noise: 0.3 px per axis
  const Scene c = io::ReadScene(dir.Path("c/scene.json"));
  const auto j = io::ReadJsonFile(c.images[0].camera_path);
  EXPECT_NE(j["correction"][0].get<double>(), 0.0);
}

// Pointing biases injected per image (synth's misregistration.rpc_bias_px) are recovered on tie
// points and GCPs together, and matching the corrected scene gives the heights of the true one.
TEST(RpcPipeline, TiePointsRecoverInjectedPointingBiases) {
  testing::ScratchDir dir;
  const std::string scene = SmallRpcScene(dir, R"({ "rotation_deg": 0, "position_m": 0, "rpc_bias_px": 3 })",
                                          R"({ "count": 12, "noise_px": 0.02 })");
  const auto meta = io::ReadJsonFile(scene + "/synth.json");
  const auto r = RunCli({"coregister", scene + "/scene.json", "--tie-points", "--out", dir.Path("c/scene.json"),
                         "--report", dir.Path("c")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rep = io::ReadJsonFile(dir.Path("c/coregister.json"));
  for (const auto& [id, bias] : meta["stats"]["rpc_bias_px"].items()) {
    SCOPED_TRACE(id);
    ASSERT_NEAR(std::hypot(bias[0].get<double>(), bias[1].get<double>()), 3, 1e-9);
    const auto& c = rep["rpc_corrections"][id];
    EXPECT_NEAR(c[0].get<double>(), -bias[0].get<double>(), 0.05);
    EXPECT_NEAR(c[3].get<double>(), -bias[1].get<double>(), 0.05);
  }
  // SIFT on 300 x 240 renders without supersampling localises to a few tenths of a pixel.
  for (const auto& p : rep["rpc_pairs"]) {
    EXPECT_LT(p["vertical_parallax_rms_px"]["after"].get<double>(), 0.7) << p;
    EXPECT_GT(p["vertical_parallax_rms_px"]["before"].get<double>(), 2) << p;
  }
  // Matching after co-registration = matching with the true cameras.
  const std::string range = "100,250";
  ASSERT_EQ(RunCli({"match", dir.Path("c/scene.json"), "--ref", "v01", "--out", dir.Path("corrected.tif"),
                    "--depth-range", range}).code, 0);
  ASSERT_EQ(RunCli({"match", scene + "/truth/scene.json", "--ref", "v01", "--out", dir.Path("true.tif"),
                    "--depth-range", range}).code, 0);
  const RasterF a = io::ReadFloatRaster(dir.Path("corrected.tif")), b = io::ReadFloatRaster(dir.Path("true.tif"));
  size_t both = 0, close = 0;
  for (size_t i = 0; i < a.Size(); ++i)
    if (IsValid(a.Data()[i]) && IsValid(b.Data()[i])) {
      ++both;
      close += std::abs(a.Data()[i] - b.Data()[i]) < 0.3;  // 1 GSD
    }
  ASSERT_GT(both, a.Size() / 2);
  EXPECT_GT(double(close) / both, 0.97);
}

}  // namespace
}  // namespace dimkit
