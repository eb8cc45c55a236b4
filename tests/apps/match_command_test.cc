// dimkit match / stereo as a user runs them: the synthetic default scene with 2-5 views against
// its exact truth, bad input refused before any work with nothing written, Middlebury pairs
// (when ../shared is present) against regression thresholds.
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval/metrics.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit::testing {
namespace {
namespace fs = std::filesystem;

const std::string kScene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/scene.json";
const std::string kTruth = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/depth/";

eval::Metrics EvalDepth(const std::string& pred, const std::string& gt, double gsd) {
  const RasterF p = io::ReadFloatRaster(pred), g = io::ReadFloatRaster(gt);
  MemoryRasterSource ps(&p, pred), gs(&g, gt);
  eval::EvalOptions o;
  o.gsd = gsd;
  return eval::Evaluate(ps, gs, {{"all", nullptr}}, o).Headline();
}

// D_3xGSD (index 3 of 1, 1.5, 2, 3, 5) of v02 matched with the first n - 1 of its neighbours.
TEST(MatchCommand, MoreViewsGiveMoreAccurateDepth) {
  ScratchDir dir;
  const std::vector<std::string> views = {"v01,v03", "v01,v03,v00", "v01,v03,v00,v04"};
  // Measured on this scene (docs/matching.md): D_3xGSD 46.8, 58.9, 62.7, 69.8 % and completeness
  // 65.1, 78.5, 80.4, 87.8 % for 2, 3, 4, 5 views. Floors a little below, so a regression fails.
  const std::vector<double> floor_d3 = {44, 56, 60, 67}, floor_completeness = {62, 75, 77, 85};
  std::vector<double> d3;
  for (int n = 2; n <= 5; ++n) {
    const std::string out = dir.Path("v02_" + std::to_string(n) + ".tif");
    const std::string v = n == 2 ? "v03" : views[n - 3];
    const CliResult r = RunCli({"match", kScene, "--ref", "v02", "--views", v, "--out", out});
    ASSERT_EQ(r.code, 0) << r.err;
    const eval::Metrics m = EvalDepth(out, kTruth + "v02.tif", 0.08);
    d3.push_back(m.d[3]);
    EXPECT_GT(m.d[3], floor_d3[n - 2]) << n << " views";
    EXPECT_GT(m.completeness, floor_completeness[n - 2]) << n << " views";
  }
  for (size_t i = 1; i < d3.size(); ++i) EXPECT_GT(d3[i], d3[i - 1]) << "views " << i + 2;
  // The sidecar lists what was used.
  const nlohmann::json j = io::ReadJsonFile(dir.Path("v02_5.json"));
  EXPECT_EQ(j["queries"].size(), 4u);
  EXPECT_EQ(j["aggregation"], "mean");
  EXPECT_GE(j["levels"].size(), 2u);
  EXPECT_TRUE(j["levels"][0].contains("sweep_seconds"));
}

TEST(MatchCommand, ChoosesViewsAutomaticallyWithinTheBhWindow) {
  ScratchDir dir;
  const CliResult r = RunCli({"match", kScene, "--ref", "v00", "--out", dir.Path("d.tif"),
                              "--num-views", "2", "--bh", "0.02,0.6", "--aggregation", "best-k",
                              "--confidence", dir.Path("c.tif")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = io::ReadJsonFile(dir.Path("d.json"));
  EXPECT_EQ(j["queries"].size(), 2u);
  EXPECT_EQ(j["aggregation"], "best-k");
  EXPECT_EQ(j["range"]["source"], "lidar z percentiles 0.1-99.9");
  EXPECT_TRUE(fs::exists(dir.Path("c.tif")));
}

// A scene written with absolute paths and with `edit` applied to its JSON.
std::string EditedScene(const ScratchDir& dir, const std::string& name,
                        const std::function<void(nlohmann::json*)>& edit) {
  const Scene scene = io::ReadScene(kScene);
  nlohmann::json j = io::ReadJsonFile(kScene);
  for (size_t i = 0; i < j["images"].size(); ++i) {
    j["images"][i]["image"] = scene.images[i].image_path;
    j["images"][i]["camera"] = scene.images[i].camera_path;
  }
  for (size_t i = 0; i < j["lidar"].size(); ++i) j["lidar"][i] = scene.lidar[i];
  j.erase("gcp");
  edit(&j);
  const std::string path = dir.Path(name);
  io::WriteJsonFile(path, j);
  return path;
}

TEST(MatchCommand, WithoutLidarTheRangeComesFromSiftMatches) {
  ScratchDir dir;
  const std::string scene = EditedScene(dir, "nolidar.json", [](nlohmann::json* j) { j->erase("lidar"); });
  const CliResult r = RunCli({"match", scene, "--ref", "v02", "--out", dir.Path("d.tif")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = io::ReadJsonFile(dir.Path("d.json"));
  EXPECT_EQ(j["range"]["source"].get<std::string>().rfind("sift (", 0), 0u) << j["range"];
  // The true depths of v02 span 96.8-120.7 m.
  EXPECT_LT(j["range"]["min"].get<double>(), 96.8);
  EXPECT_GT(j["range"]["max"].get<double>(), 120.7);
  EXPECT_GT(EvalDepth(dir.Path("d.tif"), kTruth + "v02.tif", 0.08).d[3], 50);
}

TEST(MatchCommand, BadInputIsRefusedWithNothingWritten) {
  ScratchDir dir;
  const std::string out = dir.Path("d.tif");
  auto expect_refused = [&](std::vector<std::string> args, const std::string& needle) {
    const CliResult r = RunCli(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir.Path("d.json")));
  };
  expect_refused({"match", kScene, "--ref", "v09", "--out", out}, "'v09' is not an image");
  expect_refused({"match", kScene, "--ref", "v00", "--out", out, "--depth-range", "120,80"}, "inverted");
  expect_refused({"match", kScene, "--ref", "v00", "--out", out, "--depth-range", "80,80"}, "range");
  expect_refused({"match", kScene, "--ref", "v00", "--out", out, "--max-memory", "0.001"}, "GB, more than --max-memory");
  expect_refused({"match", kScene, "--ref", "v00", "--out", out, "--bh", "0.9,1.5"}, "no query overlaps");
  expect_refused({"match", kScene, "--ref", "v00", "--out", out, "--similarity", "cosine"}, "needs --model");
  expect_refused({"match", kScene, "--ref", "v00", "--out", out, "--similarity", "cosine", "--model", dir.Path("none.json")}, "no such file");

  // An image whose size differs from its camera's.
  const Scene scene = io::ReadScene(kScene);
  const std::string small = dir.Path("small.tif");
  io::WriteImage8(small, Image8(10, 10, 7));
  nlohmann::json j = io::ReadJsonFile(kScene);
  j["images"][1]["image"] = small;
  for (auto& im : j["images"])
    if (im["image"] != small) im["image"] = scene.images[scene.FindImage(im["id"])].image_path;
  for (size_t i = 0; i < j["images"].size(); ++i)
    j["images"][i]["camera"] = scene.images[i].camera_path;
  for (size_t i = 0; i < j["lidar"].size(); ++i) j["lidar"][i] = scene.lidar[i];
  j.erase("gcp");
  const std::string bad = dir.Path("bad.json");
  io::WriteJsonFile(bad, j);
  expect_refused({"match", bad, "--ref", "v00", "--out", out}, "but its image");
}

TEST(StereoCommand, BadInputIsRefused) {
  ScratchDir dir;
  io::WriteImage8(dir.Path("l.png"), Image8(30, 20, 5));
  io::WriteImage8(dir.Path("r.png"), Image8(31, 20, 5));
  const std::string out = dir.Path("d.tif");
  CliResult r = RunCli({"stereo", "--left", dir.Path("l.png"), "--right", dir.Path("r.png"),
                        "--out", out, "--disparities", "0,8"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("a rectified pair has one size"), std::string::npos) << r.err;
  r = RunCli({"stereo", "--left", dir.Path("l.png"), "--right", dir.Path("l.png"), "--out", out,
              "--disparities", "8,0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("inverted"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

// Middlebury: bad > 1 px on nonocc, holes counted as bad (eval's D_1 counts them as not within).
double BadNonocc(const std::string& scene, const std::string& left, const std::string& right,
                 int dmax, double gt_scale, const std::string& out, const std::vector<std::string>& more = {}) {
  const std::string m = SharedPath("data/middlebury/" + scene);
  std::vector<std::string> args = {"stereo", "--left", m + "/" + left, "--right", m + "/" + right,
                                   "--out", out, "--disparities", "0," + std::to_string(dmax),
                                   "--levels", "1", "--fill-holes", "--subpixel", "false"};
  args.insert(args.end(), more.begin(), more.end());
  const CliResult r = RunCli(args);
  EXPECT_EQ(r.code, 0) << r.err;
  const RasterF p = io::ReadFloatRaster(out);
  RasterF g = io::ReadFloatRaster(m + "/groundtruth.png");
  for (float& v : g.Vector()) v = v == 0 ? kInvalidDepth : float(v / gt_scale);
  const Mask nonocc = io::ReadMask(m + "/nonocc.png", 255);
  RasterF mask(nonocc.Width(), nonocc.Height());
  for (size_t i = 0; i < mask.Size(); ++i) mask.Data()[i] = nonocc.Data()[i];
  MemoryRasterSource ps(&p, out), gs(&g, "gt"), ms(&mask, "nonocc");
  eval::EvalOptions o;
  o.gsd = 1;
  o.threshold = 1000;
  o.mask_min = 255;
  return 100 - eval::Evaluate(ps, gs, {{"nonocc", &ms}}, o).Headline().d[0];
}

TEST(StereoCommand, MiddleburyRegression) {
  const std::string m = SharedPath("data/middlebury");
  DIMKIT_SKIP_WITHOUT(m, "data/middlebury");
  ScratchDir dir;
  // Measured (docs/matching.md, bench/stereo_bench): tsukuba 3.56 %, venus 1.70 %; OpenCV's
  // StereoSGBM in the same bench: 4.48 % and 6.28 %.
  EXPECT_LT(BadNonocc("tsukuba", "im3.png", "im4.png", 15, 16, dir.Path("t.tif")), 3.9);
  EXPECT_LT(BadNonocc("venus", "im2.ppm", "im6.ppm", 19, 8, dir.Path("v.tif")), 2.0);
}

// The shipped model's cosine, with its default window over the costs, against NCC on a real
// pair it never saw (docs/training.md, evaluate.sh's protocol: 1.25 % against 1.53 %). Without
// the window the learned figure is worse (the window reaches the learned run: the two differ).
TEST(StereoCommand, ShippedModelBeatsNccOnVenus) {
  const std::string m = SharedPath("data/middlebury");
  DIMKIT_SKIP_WITHOUT(m, "data/middlebury");
  ScratchDir dir;
  const std::string model = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/models/dimkit-small/model.json";
  const double ncc = BadNonocc("venus", "im2.ppm", "im6.ppm", 19, 8, dir.Path("n.tif"));
  const double cosine = BadNonocc("venus", "im2.ppm", "im6.ppm", 19, 8, dir.Path("c.tif"),
                                  {"--similarity", "cosine", "--model", model});
  const double plain = BadNonocc("venus", "im2.ppm", "im6.ppm", 19, 8, dir.Path("p.tif"),
                                 {"--similarity", "cosine", "--model", model, "--learned-window", "1"});
  EXPECT_LT(cosine, ncc - 0.15) << "learned " << cosine << " %, NCC " << ncc << " %";
  EXPECT_LT(cosine, 1.4);
  EXPECT_NE(cosine, plain) << "the learned-cost window changed nothing";
}

}  // namespace
}  // namespace dimkit::testing
