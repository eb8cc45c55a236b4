// Hostile inputs of issue #25 (messages and exit codes): every command refuses an output it
// cannot write with exit 2 before any work, and each message names the input at fault in one
// line: a truncated TIFF (no GDAL lines before dimkit's own), a COLMAP camera with a negative
// focal (its file and line). (fuse's depth range that no pair can hold is in
// tests/matching/fusion_test.cc: it names the range, not a --disparities fuse never takes.)
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/robustness/robustness_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

using testing::CommandLine;
using testing::LineCount;
using testing::Probe;

TEST(Robustness, AnOutputThatCannotBeWrittenIsExit2InEveryCommand) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("m.tif"), "-q"}).code, 0);
  ASSERT_EQ(RunCli({"eval", "--pred", dir.Path("m.tif"), "--gt", dir.Path("s/truth/depth/v01.tif"), "--gsd", "0.16",
                    "--json", dir.Path("e.json"), "-q"})
                .code,
            0);
  // A regular file where an output's folder should be: what a read-only folder is to a user
  // without root (this suite runs as root in CI, where permissions do not bite).
  std::ofstream(dir.Path("file")) << "x";
  const std::string bad = dir.Path("file");
  const std::vector<std::vector<std::string>> commands = {
      {"match", scene, "--ref", "v01", "--out", bad + "/d.tif"},
      {"stereo", "--left", dir.Path("s/images/v00.tif"), "--right", dir.Path("s/images/v01.tif"), "--disparities",
       "0,4", "--out", bad + "/d.tif"},
      {"fuse", scene, "--ref", "v01", "--views", "v00", "--out", bad + "/d.tif"},
      {"mosaic", dir.Path("m.tif"), "--out", bad + "/d.tif"},
      {"dsm", dir.Path("m.tif"), "--out", bad + "/dsm.tif", "--resolution", "1"},
      {"dsm", "--lidar", dir.Path("s/lidar"), "--out", bad + "/dsm.tif", "--resolution", "1"},
      {"eval", "--pred", dir.Path("m.tif"), "--gt", dir.Path("s/truth/depth/v01.tif"), "--gsd", "0.16", "--json",
       bad + "/e.json"},
      {"report", "--out", bad + "/r", dir.Path("e.json")},
      {"convert", dir.Path("s/lidar/lidar.las"), bad + "/c.ply"},
      {"coregister", scene, "--out", bad + "/c.json"},
      {"gt", scene, "--out", bad + "/gt"},
      {"export-pairs", scene, "--out", bad + "/pairs"},
      {"synth", "--out", bad + "/scene"},
      {"workflow", scene, "--out", bad + "/wf"},
  };
  for (const auto& c : commands) {
    const auto r = RunCli(c);
    EXPECT_EQ(r.code, 2) << CommandLine(c) << "\n" << r.err;
    EXPECT_NE(r.err.find(bad), std::string::npos) << CommandLine(c) << "\n" << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << CommandLine(c) << "\n" << r.err;
  }
}

TEST(Robustness, MessagesNameTheInputAtFault) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  // A TIFF cut short.
  const std::string whole = io::ReadTextFile(dir.Path("s/images/v00.tif"));
  std::ofstream(dir.Path("cut.tif"), std::ios::binary) << whole.substr(0, 3000);
  // A COLMAP model whose camera has a negative focal length.
  fs::create_directories(dir.Path("colmap/m"));
  fs::create_directories(dir.Path("colmap/img"));
  fs::copy_file(dir.Path("s/images/v00.tif"), dir.Path("colmap/img/v00.tif"));
  std::ofstream(dir.Path("colmap/m/cameras.txt")) << "# one camera\n1 PINHOLE 192 144 -625 625 96 72\n";
  std::ofstream(dir.Path("colmap/m/images.txt")) << "1 1 0 0 0 0 0 0 1 v00.tif\n\n";
  const std::vector<Probe> probes = {
      {{"stereo", "--left", dir.Path("cut.tif"), "--right", dir.Path("s/images/v01.tif"), "--disparities", "0,4",
        "--out", dir.Path("d.tif")},
       dir.Path("cut.tif") + ": read failed"},
      {{"import", "colmap", dir.Path("colmap/m"), "--images", dir.Path("colmap/img"), "--out", dir.Path("i/scene.json")},
       dir.Path("colmap/m/cameras.txt") + ":2: camera 1 (PINHOLE): focal length must be positive"},
      {{"stereo", "--left", dir.Path("s/images/v00.tif"), "--right", dir.Path("s/images/v01.tif"), "--disparities",
        "5,2", "--out", dir.Path("d.tif")},
       "--disparities: empty or inverted range 5,2"},
      {{"gt", scene, "--out", dir.Path("g"), "--images", ","}, "--images: no image id given"},
  };
  for (const Probe& p : probes) {
    const auto r = RunCli(p.args);
    EXPECT_EQ(r.code, 2) << CommandLine(p.args) << "\n" << r.err;
    EXPECT_NE(r.err.find(p.fragment), std::string::npos) << CommandLine(p.args) << "\n" << r.err;
    EXPECT_EQ(r.err.find("--disparities", 0) != std::string::npos, p.fragment.find("--disparities") != std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("ERROR 1"), std::string::npos) << "a raw GDAL line: " << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << CommandLine(p.args) << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(dir.Path("i")));
  EXPECT_FALSE(fs::exists(dir.Path("d.tif")));
}

// Silent nonsense: a float image with a block of NaN (a satellite product's nodata) was matched
// as a grey-0 plateau and reported valid there.
TEST(Robustness, NoMatchWhereTheReferenceHasNoData) {
  testing::ScratchDir dir;
  ASSERT_FALSE(testing::TinyScene(dir).empty());
  const std::string left = dir.Path("s/images/v01.tif"), right = dir.Path("s/images/v02.tif");
  RasterF f = io::ReadFloatRaster(left);
  for (int y = 40; y < 100; ++y)
    for (int x = 60; x < 140; ++x) f.At(x, y) = std::nanf("");
  io::WriteFloatGeoTiff(dir.Path("holed.tif"), f);
  const auto r = RunCli({"stereo", "--left", dir.Path("holed.tif"), "--right", right, "--disparities", "0,12", "--out",
                         dir.Path("d.tif"), "-q"});
  ASSERT_EQ(r.code, 0) << r.err;
  const RasterF d = io::ReadFloatRaster(dir.Path("d.tif"));
  int64_t inside = 0, valid_outside = 0;
  for (int y = 0; y < d.Height(); ++y)
    for (int x = 0; x < d.Width(); ++x) {
      const bool hole = y >= 40 && y < 100 && x >= 60 && x < 140;
      if (hole) inside += IsValid(d.At(x, y));
      else valid_outside += IsValid(d.At(x, y));
    }
  EXPECT_EQ(inside, 0) << "matches reported where the reference has no data ";
  EXPECT_GT(valid_outside, d.Size() / 3) << "the rest is still matched";
  EXPECT_GT(io::ReadJsonFile(dir.Path("d.json"))["reference_nodata_removed"].get<int64_t>(), 1000);
}

}  // namespace
}  // namespace dimkit
