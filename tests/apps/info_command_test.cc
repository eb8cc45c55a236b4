#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_runner.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "tests/test_util.h"

namespace dimkit::apps {
namespace {

using testing::CliResult;
CliResult Dimkit(std::vector<std::string> args) { return testing::RunCli(std::move(args)); }

TEST(InfoCommand, PointCloudJsonComputedFromPoints) {
  testing::ScratchDir dir;
  PointCloud c;
  c.PushBack(600000.5, 6800000.25, 10);
  c.PushBack(600010.5, 6800003.25, -2);
  io::WritePointCloud(dir.Path("c.las"), c);
  const CliResult r = Dimkit({"info", dir.Path("c.las"), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["points"], 2);
  EXPECT_EQ(j["las_version"], "1.4");
  EXPECT_EQ(j["point_format"], 6);
  EXPECT_NEAR(j["bounds"][0].get<double>(), 600000.5, 1e-9);
  EXPECT_NEAR(j["bounds"][5].get<double>(), 10, 1e-9);
}

TEST(InfoCommand, FloatRasterStatistics) {
  testing::ScratchDir dir;
  RasterF r(3, 2, 5.0f);
  r.At(0, 0) = kInvalidDepth;
  r.At(2, 1) = -1.5f;
  io::WriteFloatGeoTiff(dir.Path("d.tif"), r);
  const CliResult run = Dimkit({"info", dir.Path("d.tif"), "--json"});
  ASSERT_EQ(run.code, 0) << run.err;
  const auto j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["width"], 3);
  EXPECT_EQ(j["height"], 2);
  EXPECT_EQ(j["bands"], 1);
  EXPECT_EQ(j["type"], "Float32");
  EXPECT_EQ(j["valid"], 5);
  EXPECT_EQ(j["min"], -1.5);
  EXPECT_EQ(j["max"], 5.0);
}

// An integer image: the grey range matching would use, or why there is none.
TEST(InfoCommand, ImageGreyRange) {
  testing::ScratchDir dir;
  Image16 im(40, 30);
  for (size_t i = 0; i < im.Size(); ++i) im.Data()[i] = uint16_t(300 + (i * 37) % 900);
  io::WriteImage16(dir.Path("p.tif"), im, 12);
  CliResult run = Dimkit({"info", dir.Path("p.tif"), "--json"});
  ASSERT_EQ(run.code, 0) << run.err;
  auto j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["grey_range"]["source"], "NBITS=12");
  EXPECT_EQ(j["grey_range"]["max"], 4095);
  io::WriteImage16(dir.Path("c.tif"), Image16(8, 8, 500));
  run = Dimkit({"info", dir.Path("c.tif"), "--json"});
  ASSERT_EQ(run.code, 0) << run.err;
  j = nlohmann::json::parse(run.out);
  EXPECT_NE(j["grey_range"].get<std::string>().find("constant"), std::string::npos) << j;
}

// A scene's info opens every file it lists: the first that is missing or does not parse is
// exit 2 naming it; --json lists what was found.
TEST(InfoCommand, SceneValidatesEveryListedFile) {
  testing::ScratchDir dir;
  const std::string scene = dir.Path("s/scene.json");
  auto make = [&] {
    std::filesystem::remove_all(dir.Path("s"));
    const CliResult r = Dimkit({"synth", "--config", std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json",
                                "--out", dir.Path("s")});
    ASSERT_EQ(r.code, 0) << r.err;
  };
  make();
  const CliResult ok = Dimkit({"info", scene, "--json"});
  ASSERT_EQ(ok.code, 0) << ok.err;
  const auto j = nlohmann::json::parse(ok.out);
  EXPECT_EQ(j["valid"], true);
  ASSERT_EQ(j["images"].size(), 5u);
  EXPECT_EQ(j["images"][0]["width"], 192);
  EXPECT_EQ(j["images"][0]["model"], "pinhole");
  ASSERT_EQ(j["lidar"].size(), 1u);
  EXPECT_GT(j["lidar"][0]["points"].get<int64_t>(), 1000);
  EXPECT_EQ(j["gcp"]["points"], 12);
  EXPECT_EQ(Dimkit({"info", scene}).code, 0);

  auto expect_refused = [&](const std::string& what, const std::string& needle) {
    const CliResult r = Dimkit({"info", scene});
    EXPECT_EQ(r.code, 2) << what;
    EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what;
  };
  std::filesystem::remove(dir.Path("s/images/v02.tif"));
  expect_refused("missing image", "v02.tif");
  make();
  std::ofstream(dir.Path("s/images/v01.tif")) << "not a tiff";
  expect_refused("unreadable image", "v01.tif");
  make();
  {  // a camera of another size than its image
    nlohmann::json cam = nlohmann::json::parse(std::ifstream(dir.Path("s/cameras/v03.json")));
    cam["width"] = 200;
    std::ofstream(dir.Path("s/cameras/v03.json")) << cam.dump();
  }
  expect_refused("camera size", "v03.json");
  make();
  std::filesystem::resize_file(dir.Path("s/lidar/lidar.las"), 500);
  expect_refused("truncated lidar", "lidar.las");
  make();
  std::ofstream(dir.Path("s/gcp/observations.csv"), std::ios::app) << "g000,v99,10,10,0.3\n";
  expect_refused("observation in an unknown image", "v99");
}

TEST(InfoCommand, ExitCodesOfCliMd) {
  EXPECT_EQ(Dimkit({"--help"}).code, 0);
  const CliResult help = Dimkit({"info", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--json"), std::string::npos);
  const CliResult missing = Dimkit({"info", "/nonexistent/x.las"});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/x.las"), std::string::npos);
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1);  // one clear line
  EXPECT_EQ(Dimkit({"info"}).code, 2);
  EXPECT_EQ(Dimkit({"info", "a", "--bogus"}).code, 2);
  EXPECT_EQ(Dimkit({}).code, 2);
}

}  // namespace
}  // namespace dimkit::apps
