#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/las.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;

TEST(SynthCommand, WritesTheDocumentedLayout) {
  testing::ScratchDir dir;
  const std::string out = dir.Path("scene");
  const auto r = testing::RunCli({"synth", "--out", out, "--config",
                                  std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json",
                                  "--seed", "3"});
  ASSERT_EQ(r.code, 0) << r.err;
  const Scene s = io::ReadScene(out + "/scene.json");
  EXPECT_EQ(s.images.size(), 5u);
  EXPECT_EQ(s.crs, "EPSG:2154");
  for (const auto& im : s.images) {
    EXPECT_TRUE(fs::exists(im.image_path));
    const auto cam = io::ReadCamera(im.camera_path, s.crs);
    const io::RasterInfo info = io::ReadRasterInfo(im.image_path);
    EXPECT_EQ(info.width, cam->Width());
    EXPECT_TRUE(fs::exists(out + "/truth/cameras/" + im.id + ".json"));
    EXPECT_EQ(io::ReadRasterInfo(out + "/truth/depth/" + im.id + ".tif").type, "Float32");
    EXPECT_TRUE(fs::exists(out + "/truth/masks/" + im.id + "_lidar_seen.png"));
  }
  EXPECT_TRUE(fs::exists(out + "/truth/masks/occlusion_v00_v01.png"));
  io::LasReader las(s.lidar.at(0));
  EXPECT_EQ(las.Header().version_minor, 4);
  EXPECT_EQ(las.Header().point_format, 6);
  EXPECT_GT(las.Header().min[1], 6e6);
  EXPECT_FALSE(io::ReadGroundPoints(s.gcp_ground).empty());
  EXPECT_FALSE(io::ReadObservations(s.gcp_observations).empty());
  const auto meta = io::ReadJsonFile(out + "/synth.json");
  EXPECT_EQ(meta["config"]["seed"], 3);
  // Running again replaces the previous output.
  EXPECT_EQ(testing::RunCli({"synth", "--out", out, "--config",
                             std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"}).code, 0);
  // Nothing but the scene folder was left next to it.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.Root())) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(SynthCommand, BadConfigExitsTwoAndWritesNothing) {
  testing::ScratchDir dir;
  std::ofstream(dir.Path("bad.json")) << R"({"render": {"supersampling": 9}})";
  const auto r = testing::RunCli({"synth", "--out", dir.Path("scene"), "--config", dir.Path("bad.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("render.supersampling"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.Path("scene")));
  fs::create_directories(dir.Path("mine"));
  std::ofstream(dir.Path("mine/precious.txt")) << "x";
  const auto r2 = testing::RunCli({"synth", "--out", dir.Path("mine"), "--config",
                                   std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"});
  EXPECT_EQ(r2.code, 2);
  EXPECT_TRUE(fs::exists(dir.Path("mine/precious.txt")));
}

}  // namespace
}  // namespace dimkit
