// Hostile inputs of issue #37: the files a command derives or finds (sidecars, the scene and
// cameras a sidecar names, images found under --images) are inputs for the output checks; a
// grid made from the data's extent holds every point; Nuth & Kaab has a bound; values that
// cannot be right (negative depths, a geocentric grid, slope classes below 0, a geoid that does
// not cover) are refused by name.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "io/dsm_io.h"
#include "io/las.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/io/orientation_writers.h"
#include "tests/robustness/robustness_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::CommandLine;
using testing::LineCount;
using testing::RunCli;

// The scene's cameras as a COLMAP text model in `folder`.
void WriteColmapOf(const Scene& s, const std::string& folder) {
  testing::NamedCameras cams;
  for (const SceneImage& im : s.images)
    cams.emplace_back(im.id, *dynamic_cast<const PinholeCamera*>(io::ReadCamera(im.camera_path, s.crs).get()));
  testing::WriteColmapModel(folder, cams, "OPENCV", false);
}

TEST(DerivedInputs, DsmNeverWritesOverTheFilesItsMapsLeadTo) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("run/v01.tif"), "-q"}).code, 0);
  const std::string manifest = io::ReadTextFile(scene);
  const std::string sidecar = io::ReadTextFile(dir.Path("run/v01.json"));
  // --out's sidecar would be the scene manifest the map's sidecar names; --out .tiff beside the
  // map would replace the map's own sidecar; --count on a camera; --spread on an image.
  const std::vector<std::pair<std::vector<std::string>, std::string>> probes = {
      {{"dsm", dir.Path("run/v01.tif"), "--out", dir.Path("s/scene.tif"), "--resolution", "1"}, "the scene"},
      {{"dsm", dir.Path("run/v01.tif"), "--out", dir.Path("run/v01.tiff"), "--resolution", "1"},
       "the sidecar of map"},
      {{"dsm", dir.Path("run/v01.tif"), "--out", dir.Path("d.tif"), "--count", dir.Path("s/cameras/v01.json"),
        "--resolution", "1"},
       "the camera of v01"},
      {{"dsm", dir.Path("run/v01.tif"), "--out", dir.Path("d.tif"), "--spread", dir.Path("s/images/v02.tif"),
        "--resolution", "1"},
       "image v02"},
  };
  for (const auto& [args, names] : probes) {
    const auto r = RunCli(args);
    EXPECT_EQ(r.code, 2) << CommandLine(args) << "\n" << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << CommandLine(args) << "\n" << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << r.err;
  }
  EXPECT_EQ(io::ReadTextFile(scene), manifest);
  EXPECT_EQ(io::ReadTextFile(dir.Path("run/v01.json")), sidecar);
  EXPECT_TRUE(testing::Temporaries(dir.Root().string()).empty());
}

TEST(DerivedInputs, ImportNeverReplacesAnImageItFound) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  const Scene s = io::ReadScene(scene);
  WriteColmapOf(s, dir.Path("colmap"));
  const std::string image = io::ReadTextFile(dir.Path("s/images/v00.tif"));
  const std::vector<std::string> args = {"import", "colmap", dir.Path("colmap"), "--images", dir.Path("s/images"),
                                         "--out", dir.Path("s/images/v00.tif")};
  const auto r = RunCli(args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("an image found in --images"), std::string::npos) << r.err;
  EXPECT_EQ(io::ReadTextFile(dir.Path("s/images/v00.tif")), image);
  EXPECT_TRUE(testing::Temporaries(dir.Root().string()).empty());
}

// Points on the corners of a 10 m square, LAS-quantised onto the cell edges: the default grid
// (the header's bounds) must hold all five, not drop those on the east and south edges.
TEST(DerivedInputs, TheDataExtentHoldsThePointsOnItsEdges) {
  testing::ScratchDir dir;
  PointCloud c;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{1000, 2000}, {1010, 2000}, {1000, 2010},
                                                                    {1010, 2010}, {1005, 2005}})
    c.PushBack(x, y, 50, 2);
  io::WriteLas(dir.Path("square.las"), c, {});
  const auto r = RunCli({"dsm", "--lidar", dir.Path("square.las"), "--out", dir.Path("d.tif"), "--resolution", "1",
                         "--lidar-crs", "EPSG:32631", "-q"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = io::ReadJsonFile(dir.Path("d.json"));
  EXPECT_EQ(j["points"]["inside_grid"], 5);
  EXPECT_EQ(j["cells"]["valid"], 5);
}

TEST(DerivedInputs, NuthKaabIterationsHaveABound) {
  testing::ScratchDir dir;
  const auto r = RunCli({"eval", "--dsm", "--pred", dir.Path("p.tif"), "--gt", dir.Path("g.tif"), "--nk-iterations",
                         "1000000"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--nk-iterations: expected 1 to 100"), std::string::npos) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
}

// A flag's value that does not parse: one line naming the flag, what it takes and what it got.
TEST(DerivedInputs, ParseErrorsAreOneLineNamingTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> probes = {
      {{"dsm", "m.tif", "--out", "d.tif", "--fill", "1e9"}, "--fill: expected an integer, got '1e9'"},
      {{"dsm", "m.tif", "--out", "d.tif", "--bounds", "a,b,c,d"}, "--bounds: expected 4 comma-separated values, each a number"},
      {{"eval", "--pred", "p.tif", "--gt", "g.tif", "--gsd", "fine"}, "--gsd: expected a number, got 'fine'"},
  };
  for (const auto& [args, message] : probes) {
    const auto r = RunCli(args);
    EXPECT_EQ(r.code, 2) << CommandLine(args);
    EXPECT_NE(r.err.find(message), std::string::npos) << CommandLine(args) << "\n" << r.err;
    EXPECT_NE(r.err.find("(see 'dimkit " + args[0] + " --help')"), std::string::npos) << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << r.err;
  }
}

// A refused or failed command leaves no folder it made for its outputs.
TEST(DerivedInputs, FailuresLeaveNoNewFolders) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  const Scene s = io::ReadScene(scene);
  WriteColmapOf(s, dir.Path("colmap"));
  // The manifest named like the cameras folder beside it: refused once both are staged.
  auto r = RunCli({"import", "colmap", dir.Path("colmap"), "--images", dir.Path("s/images"), "--out",
                   dir.Path("new/a/cameras")});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir.Path("new"))) << r.err;
  // A coregistration that fails in the solve (an observation of an image the scene lacks).
  {
    std::ofstream obs(s.gcp_observations, std::ios::app);
    obs << "g000,nowhere,10,10,0.5\n";
  }
  r = RunCli({"coregister", scene, "--out", dir.Path("new/b/c.json"), "--report", dir.Path("new/r")});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("nowhere"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.Path("new"))) << r.err;
}

TEST(DerivedInputs, ValuesThatCannotBeRightAreRefusedByName) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("run/v01.tif"), "-q"}).code, 0);
  // A depth map with negative depths (a disparity map given as depth?) would put points above
  // the cameras.
  RasterF d = io::ReadFloatRaster(dir.Path("run/v01.tif"));
  for (size_t i = 0; i < d.Size(); i += 50) d.Data()[i] = -d.Data()[i];
  io::WriteFloatGeoTiff(dir.Path("neg/v01.tif"), d);
  fs::copy_file(dir.Path("run/v01.json"), dir.Path("neg/v01.json"));
  const std::vector<std::pair<std::vector<std::string>, std::string>> probes = {
      {{"dsm", dir.Path("neg/v01.tif"), "--out", dir.Path("a.tif"), "--resolution", "1"}, "depth <= 0"},
      {{"dsm", dir.Path("run/v01.tif"), "--out", dir.Path("b.tif"), "--resolution", "1", "--crs", "EPSG:4978"},
       "geocentric"},
  };
  for (const auto& [args, message] : probes) {
    const auto r = RunCli(args);
    EXPECT_EQ(r.code, 2) << CommandLine(args) << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << CommandLine(args) << "\n" << r.err;
  }
  ASSERT_EQ(RunCli({"dsm", dir.Path("run/v01.tif"), "--out", dir.Path("dsm.tif"), "--resolution", "1", "-q"}).code, 0);
  auto r = RunCli({"eval", "--dsm", "--pred", dir.Path("dsm.tif"), "--gt", dir.Path("dsm.tif"), "--slope-classes",
                   "-5,0,10"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--slope-classes: expected bounds of 0 % or more"), std::string::npos) << r.err;
  // A geoid grid far from the data: the conversion would leave every height as it was.
  RasterF n(10, 10, 45.0f);
  GeoReference g;
  g.transform = {100, 0.5, 0, -30, 0, -0.5};  // 100-105 E, 30-35 S
  g.crs_wkt = io::CrsWkt("EPSG:4326", "geoid");
  n.SetGeo(g);
  io::WriteFloatGeoTiff(dir.Path("geoid.tif"), n);
  r = RunCli({"eval", "--dsm", "--pred", dir.Path("dsm.tif"), "--gt", dir.Path("dsm.tif"), "--pred-heights",
              "ellipsoid", "--gt-heights", "geoid", "--geoid", dir.Path("geoid.tif"), "--no-coregister"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--geoid " + dir.Path("geoid.tif") + ": does not cover the data"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace dimkit
