// Hostile command lines of issue #25 (paths and JSON): each gives exit 2 with one line naming
// the flags or the file and field, and leaves every input as it was.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "tests/robustness/robustness_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

using testing::CommandLine;
using testing::Probe;

TEST(Robustness, OutputsThatAreInputsOrEachOtherAreRefusedBeforeAnyWork) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir), ref = dir.Path("s/images/v01.tif");
  ASSERT_FALSE(scene.empty());
  const std::string cam = dir.Path("s/cameras/v01.json");
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("m.tif"), "-q"}).code, 0);
  const std::string pred = dir.Path("m.tif");
  const std::string link = dir.Path("link.tif");
  fs::create_symlink(ref, link);
  const std::vector<Probe> probes = {
      {{"match", scene, "--ref", "v01", "--out", ref}, "--out " + ref + " is also image v01"},
      {{"match", scene, "--ref", "v01", "--out", link}, "is also image v01"},  // through a link
      {{"match", scene, "--ref", "v01", "--out", dir.Path("a.tif"), "--sidecar", cam}, "is also the camera of v01"},
      {{"match", scene, "--ref", "v01", "--out", dir.Path("a.tif"), "--confidence", dir.Path("a.tif")},
       "--confidence and --out are the same file"},
      {{"match", scene, "--ref", "v01", "--out", dir.Path("a.tif"), "--sidecar", dir.Path("a.tif")},
       "--sidecar and --out are the same file"},
      {{"stereo", "--left", ref, "--right", dir.Path("s/images/v02.tif"), "--out", ref, "--disparities", "0,8"},
       "--out " + ref + " is also --left"},
      {{"fuse", scene, "--ref", "v01", "--views", "v00,v02", "--out", dir.Path("a.tif"), "--sidecar", scene},
       "is also the scene"},
      {{"mosaic", pred, "--out", pred}, "--out " + pred + " is also tile"},
      {{"dsm", pred, "--out", pred, "--resolution", "1"}, "--out " + pred + " is also map"},
      {{"dsm", "--lidar", dir.Path("s/lidar/lidar.las"), "--out", dir.Path("d.tif"), "--resolution", "1", "--count",
        dir.Path("d.json")},
       "--count and the sidecar of --out are the same file"},
      {{"eval", "--dsm", "--pred", pred, "--gt", pred, "--diff", pred}, "--diff " + pred + " is also --pred"},
      {{"eval", "--pred", pred, "--gt", pred, "--gsd", "0.16", "--error-map", pred}, "--error-map " + pred + " is also --pred"},
      {{"eval", "--pred", pred, "--gt", pred, "--gsd", "0.16", "--json", dir.Path("e.json"), "--histogram",
        dir.Path("e.json")},
       "--histogram and --json are the same file"},
      {{"coregister", scene, "--out", scene}, "is also the scene"},
      {{"convert", dir.Path("s/lidar/lidar.las"), dir.Path("s/lidar/lidar.las")}, "the output"},
  };
  const std::string before_ref = io::ReadTextFile(ref), before_scene = io::ReadTextFile(scene), before_pred = io::ReadTextFile(pred), before_cam = io::ReadTextFile(cam);
  for (const Probe& p : probes) {
    const auto r = RunCli(p.args);
    const std::string cmd = CommandLine(p.args);
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find(p.fragment), std::string::npos) << cmd << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << "\n" << r.err;
  }
  EXPECT_EQ(io::ReadTextFile(ref), before_ref);
  EXPECT_EQ(io::ReadTextFile(scene), before_scene);
  EXPECT_EQ(io::ReadTextFile(pred), before_pred);
  EXPECT_EQ(io::ReadTextFile(cam), before_cam);
  EXPECT_FALSE(fs::exists(dir.Path("a.tif")));
}

TEST(Robustness, JsonThatCannotBeHeldNamesTheFileAndField) {
  testing::ScratchDir dir;
  const std::string base = R"({"model": "pinhole", "width": 10, "height": 10, "fx": FX, "fy": 10, "cx": 5, "cy": 5,
    "rotation": [[1,0,0],[0,1,0],[0,0,1]], "center": [0,0,0] DUP})";
  auto write = [&](const std::string& name, const std::string& fx, const std::string& dup) {
    std::string s = base;
    s.replace(s.find("FX"), 2, fx);
    s.replace(s.find("DUP"), 3, dup);
    std::ofstream(dir.Path(name)) << s;
    return dir.Path(name);
  };
  const std::vector<Probe> probes = {
      {{"info", write("big.json", "1e999", "")}, "big.json:1:"},
      {{"info", write("nan.json", "NaN", "")}, "nan.json:1:"},
      {{"info", write("dup.json", "10", R"(, "fx": 12)")}, "field 'fx' is given twice"},
      {{"info", write("dupd.json", "10", R"(, "distortion": {"k1": 0, "k1": 1})")}, "field 'distortion.k1' is given twice"},
      {{"info", write("huge.json", "1e308", "")}, "not a camera's"},
  };
  for (const Probe& p : probes) {
    const auto r = RunCli(p.args);
    EXPECT_NE(r.code, 0) << p.args[1];
    EXPECT_NE((r.err + r.out).find(p.fragment), std::string::npos) << p.args[1] << "\n" << r.err << r.out;
  }
}

TEST(Robustness, WorkflowArgumentsAreCheckedOnce) {
  testing::ScratchDir dir;
  const std::string scene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/scene.json";
  const std::vector<Probe> probes = {
      {{"workflow", scene, "--out", dir.Path("w"), "--gsd", "-1"}, "--gsd: expected a positive GSD"},
      {{"workflow", scene, "--out", dir.Path("w"), "--num-views", "0"}, "--num-views: expected at least 1"},
      {{"workflow", scene, "--out", dir.Path("w"), "--tile-margin", "-1"}, "--tile-margin: expected >= 0"},
      {{"workflow", scene, "--out", dir.Path("w"), "--stages", ""}, "--stages: no stage given"},
      {{"workflow", scene, "--out", dir.Path("w"), "--stages", "gt,,match"}, "--stages: an empty stage"},
      {{"workflow", scene, "--out", dir.Path("w"), "--dimkit", "/nope"}, "--dimkit /nope: not an executable file"},
      // --match-args parsed and checked as match does, before a Snakefile is written.
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--no-such-flag 3"}, "--no-such-flag"},
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--window 4"}, "--match-args '--window 4'"},
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--step-px abc"}, "--step-px"},
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--out x.tif"}, "--out is set for each job"},
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--views v00,v99"}, "'v99' is not an image"},
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--model 'no such.json'"}, "no such.json: no such file"},
      {{"workflow", scene, "--out", dir.Path("w"), "--match-args", "--depth-range '1,2"}, "unterminated"},
  };
  for (const Probe& p : probes) {
    const auto r = RunCli(p.args);
    EXPECT_EQ(r.code, 2) << p.args.back() << r.err;
    EXPECT_NE(r.err.find(p.fragment), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.Path("w/Snakefile")));
  }
}

TEST(Robustness, MosaicSidecarsThatLieAreRefused) {
  testing::ScratchDir dir;
  const std::string scene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/scene.json";
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v00", "--out", dir.Path("a.tif"), "--tile", "0,0,160,120", "-q"}).code, 0);
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("b.tif"), "--tile", "160,0,160,120", "-q"}).code, 0);
  auto r = RunCli({"mosaic", dir.Path("a.tif"), dir.Path("b.tif"), "--out", dir.Path("m.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("tiles of different images do not join"), std::string::npos) << r.err;
  std::string side = io::ReadTextFile(dir.Path("a.json"));
  const size_t at = side.find("\"image_size\"");
  ASSERT_NE(at, std::string::npos);
  side.replace(at, side.find(']', at) - at + 1, "\"image_size\": [100000000, 100000000]");
  std::ofstream(dir.Path("a.json")) << side;
  r = RunCli({"mosaic", dir.Path("a.tif"), "--out", dir.Path("m.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("field 'image_size': 100000000 x 100000000"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.Path("m.tif")));
}

}  // namespace
}  // namespace dimkit
