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
