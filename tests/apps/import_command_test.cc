// dimkit import end to end: the tiny synthetic block's true cameras written as a COLMAP model
// (in a transformed frame, binary, with tie points) and as a MicMac Ori- folder, imported; the
// scenes pass `dimkit info` and give the same GT depth maps through `dimkit gt` as the original.
#include <filesystem>
#include <fstream>
#include <iomanip>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/raster_io.h"
#include "io/atomic_file.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/io/orientation_writers.h"
#include "tests/test_util.h"

namespace dimkit::apps {
namespace {
using testing::CliResult;
using testing::RunCli;

testing::NamedCameras SceneCameras(const Scene& s) {
  testing::NamedCameras cams;
  for (const SceneImage& im : s.images) {
    const auto cam = io::ReadCamera(im.camera_path, s.crs);
    cams.emplace_back(im.id, *dynamic_cast<const PinholeCamera*>(cam.get()));
  }
  return cams;
}

double MaxDepthGap(const std::string& a, const std::string& b) {
  const RasterF x = io::ReadFloatRaster(a), y = io::ReadFloatRaster(b);
  EXPECT_EQ(x.Width(), y.Width());
  double worst = 0;
  for (size_t i = 0; i < x.Vector().size(); ++i) {
    const float u = x.Vector()[i], v = y.Vector()[i];
    if (IsValid(u) != IsValid(v)) return 1e9;
    if (IsValid(u)) worst = std::max(worst, double(std::abs(u - v)));
  }
  return worst;
}

TEST(ImportCommand, ColmapAndMicmacScenesGiveTheOriginalsGt) {
  testing::ScratchDir dir;
  ASSERT_EQ(RunCli({"synth", "--config", std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json", "--out",
                    dir.Path("s")})
                .code,
            0);
  const Scene original = io::ReadScene(dir.Path("s/scene.json"));
  const testing::NamedCameras cams = SceneCameras(original);
  // COLMAP in a local frame: X_world = s A X + b.
  const double s = 0.01;
  const Eigen::Matrix3d a = Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d b(600050, 6800050, 100);
  std::vector<testing::ColmapTiePoint> ties;
  {  // two tie points seen by every camera
    for (const Eigen::Vector3d& w : {Eigen::Vector3d(600040, 6800040, 120), Eigen::Vector3d(600060, 6800055, 125)}) {
      testing::ColmapTiePoint t;
      t.xyz = a.transpose() * (w - b) / s;
      for (size_t i = 0; i < cams.size(); ++i) {
        Eigen::Vector3d uvd;
        ASSERT_TRUE(cams[i].second.Project(w, &uvd));
        t.seen.emplace_back(int(i), Eigen::Vector2d(uvd.x() + 0.5, uvd.y() + 0.5));
      }
      ties.push_back(t);
    }
  }
  testing::WriteColmapModel(dir.Path("colmap"), cams, "OPENCV", true, s, a, b, 0.5, ties);
  std::ofstream t(dir.Path("t.txt"));
  t << std::setprecision(17);
  for (int r = 0; r < 3; ++r) t << s * a(r, 0) << " " << s * a(r, 1) << " " << s * a(r, 2) << " " << b[r] << "\n";
  t << "0 0 0 1\n";
  t.close();
  CliResult r = RunCli({"import", "colmap", dir.Path("colmap"), "--images", dir.Path("s/images"), "--out",
                        dir.Path("c/scene.json"), "--transform", dir.Path("t.txt"), "--crs", "EPSG:2154", "--lidar",
                        dir.Path("s/lidar/lidar.las"), "--tie-points"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("5 images from a binary COLMAP model"), std::string::npos) << r.out;
  // Tie points land where they were made, observations in dimkit pixels.
  const std::vector<GroundPoint> g = io::ReadGroundPoints(dir.Path("c/tie_points.csv"));
  ASSERT_EQ(g.size(), 2u);
  EXPECT_NEAR(g[0].x, 600040, 1e-6);
  EXPECT_NEAR(g[1].z, 125, 1e-6);
  const std::vector<GcpObservation> obs = io::ReadObservations(dir.Path("c/tie_observations.csv"));
  ASSERT_EQ(obs.size(), 10u);
  Eigen::Vector3d uvd;
  ASSERT_TRUE(cams[0].second.Project({600040, 6800040, 120}, &uvd));
  EXPECT_NEAR(obs[0].u, uvd.x(), 1e-6);
  // MicMac in the world frame itself.
  testing::WriteMicmacOrientation(dir.Path("mm"), "Truth", cams);
  for (const auto& [id, c] : cams)  // MicMac names the images by file: <id>.tif
    std::filesystem::copy_file(dir.Path("s/images/" + id + ".tif"), dir.Path("mm/" + id + ".tif"));
  r = RunCli({"import", "micmac", dir.Path("mm/Ori-Truth"), "--images", dir.Path("mm"), "--out",
              dir.Path("m/scene.json"), "--crs", "EPSG:2154", "--lidar", dir.Path("s/lidar/lidar.las")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("distortion held exactly (5 ModRad)"), std::string::npos) << r.out;

  ASSERT_EQ(RunCli({"gt", dir.Path("s/scene.json"), "--out", dir.Path("gt0"), "--images", "v01", "-q"}).code, 0);
  for (const std::string which : {"c", "m"}) {
    const CliResult info = RunCli({"info", dir.Path(which + "/scene.json"), "--json"});
    ASSERT_EQ(info.code, 0) << info.err;
    EXPECT_EQ(nlohmann::json::parse(info.out)["images"].size(), 5u);
    const Scene imported = io::ReadScene(dir.Path(which + "/scene.json"));
    const testing::NamedCameras back = SceneCameras(imported);
    for (size_t i = 0; i < cams.size(); ++i) {
      EXPECT_EQ(back[i].first, cams[i].first);
      EXPECT_LT(testing::MaxProjectionGap(cams[i].second, back[i].second), 1e-6) << which << " " << cams[i].first;
    }
    const CliResult gt = RunCli({"gt", dir.Path(which + "/scene.json"), "--out", dir.Path("gt_" + which), "--images",
                                 "v01", "-q"});
    ASSERT_EQ(gt.code, 0) << gt.err;
    EXPECT_LT(MaxDepthGap(dir.Path("gt0/v01/depth.tif"), dir.Path("gt_" + which + "/v01/depth.tif")), 1e-3) << which;
  }
}

TEST(ImportCommand, BadInputsExit2) {
  testing::ScratchDir dir;
  const CliResult none = RunCli({"import", "colmap", dir.Path("x"), "--images", dir.Path("i"), "--out",
                                 dir.Path("o/scene.json")});
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("not a folder"), std::string::npos) << none.err;
  // Images that are not where --images says.
  testing::NamedCameras cams;
  cams.emplace_back("a", PinholeCamera(64, 48, 100, 100, 31.5, 23.5, {}, Eigen::Matrix3d::Identity(),
                                       Eigen::Vector3d(0, 0, -10)));
  testing::WriteColmapModel(dir.Path("m"), cams, "PINHOLE", false);
  const CliResult missing = RunCli({"import", "colmap", dir.Path("m"), "--images", dir.Path("nowhere"), "--out",
                                    dir.Path("o/scene.json")});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("a.tif"), std::string::npos) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(dir.Path("o/scene.json")));
  const CliResult bad_t = RunCli({"import", "colmap", dir.Path("m"), "--images", dir.Path("nowhere"), "--out",
                                  dir.Path("o/scene.json"), "--transform", "1,2,3"});
  EXPECT_EQ(bad_t.code, 2);
  EXPECT_NE(bad_t.err.find("16 numbers"), std::string::npos) << bad_t.err;
  // MicMac: a <Verif> pair 0.01 px off, and an AutoCal whose SzIm is not the image's.
  cams.emplace_back("b", PinholeCamera(64, 48, 100, 100, 31.5, 23.5, OpenCvDistortion{-0.05, 0, 0, 0, 0},
                                       Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, -10)));
  std::filesystem::create_directories(dir.Path("img"));
  for (const char* id : {"a", "b"}) {
    RasterF im(64, 48);
    io::WriteFloatRaster(dir.Path(std::string("img/") + id + ".tif"), im);
  }
  testing::MicmacLens verif;
  verif.verif = 8;
  testing::WriteMicmacOrientation(dir.Path("mm"), "V", cams, verif);
  const CliResult ok = RunCli({"import", "micmac", dir.Path("mm/Ori-V"), "--images", dir.Path("img"), "--out",
                               dir.Path("v/scene.json")});
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("MicMac's <Verif>: 16 pairs reprojected, largest residual"), std::string::npos) << ok.out;
  verif.verif_move = 0.01;
  testing::WriteMicmacOrientation(dir.Path("mm"), "W", cams, verif);
  const CliResult off = RunCli({"import", "micmac", dir.Path("mm/Ori-W"), "--images", dir.Path("img"), "--out",
                                dir.Path("w/scene.json")});
  EXPECT_EQ(off.code, 2);
  EXPECT_NE(off.err.find("Orientation-a.tif.xml: <Verif> pair 0 reprojects"), std::string::npos) << off.err;
  EXPECT_NE(off.err.find("beyond MicMac's Tol 0.001"), std::string::npos) << off.err;
  EXPECT_EQ(std::count(off.err.begin(), off.err.end(), '\n'), 1) << off.err;
  EXPECT_FALSE(std::filesystem::exists(dir.Path("w/scene.json")));
  RasterF wide(80, 48);
  io::WriteFloatRaster(dir.Path("img/a.tif"), wide);
  const CliResult size = RunCli({"import", "micmac", dir.Path("mm/Ori-V"), "--images", dir.Path("img"), "--out",
                                 dir.Path("v2/scene.json")});
  EXPECT_EQ(size.code, 2);
  EXPECT_NE(size.err.find("SzIm of"), std::string::npos) << size.err;
  EXPECT_NE(size.err.find("AutoCal-a.xml"), std::string::npos) << size.err;
  EXPECT_NE(size.err.find("is 80x48"), std::string::npos) << size.err;
  // Metashape: a chunk without a transform needs --transform.
  std::ofstream(dir.Path("ms.xml"))
      << "<document><chunk><sensors><sensor id=\"0\" type=\"frame\"><resolution width=\"64\" height=\"48\"/>"
         "<calibration type=\"frame\"><f>100</f></calibration></sensor></sensors><cameras>"
         "<camera id=\"0\" sensor_id=\"0\" label=\"b\"><transform>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</transform></camera>"
         "</cameras></chunk></document>";
  const CliResult ms = RunCli({"import", "metashape", dir.Path("ms.xml"), "--images", dir.Path("img"), "--out",
                               dir.Path("ms/scene.json")});
  EXPECT_EQ(ms.code, 2);
  EXPECT_NE(ms.err.find("ms.xml: the chunk has no <transform>"), std::string::npos) << ms.err;
  const CliResult ms2 = RunCli({"import", "metashape", dir.Path("ms.xml"), "--images", dir.Path("img"), "--out",
                                dir.Path("ms/scene.json"), "--transform", "1,0,0,5, 0,1,0,6, 0,0,1,7, 0,0,0,1"});
  ASSERT_EQ(ms2.code, 0) << ms2.err;
  EXPECT_NE(ms2.out.find("1 images from"), std::string::npos) << ms2.out;
  EXPECT_NE(ms2.out.find("placed by --transform"), std::string::npos) << ms2.out;
  EXPECT_EQ(RunCli({"import", "--help"}).code, 0);
  EXPECT_EQ(RunCli({"import", "micmac", "--help"}).code, 0);
  EXPECT_EQ(RunCli({"import", "metashape", "--help"}).code, 0);
  EXPECT_EQ(RunCli({"import"}).code, 2);
}

// A folder holding the orientations of more images than --images has (MicMac's multi-band
// projects): the others are skipped and listed, or refused with --strict. A failed import into a
// folder that holds a scene leaves that scene as it was, and no staging file behind.
TEST(ImportCommand, PartialFoldersAndNoHalfWrites) {
  testing::ScratchDir dir;
  ASSERT_EQ(RunCli({"synth", "--config", std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json", "--out",
                    dir.Path("s")})
                .code,
            0);
  const testing::NamedCameras cams = SceneCameras(io::ReadScene(dir.Path("s/scene.json")));
  testing::WriteColmapModel(dir.Path("colmap"), cams, "OPENCV", false);
  std::filesystem::create_directories(dir.Path("some"));
  for (const char* id : {"v00", "v01", "v02"})
    std::filesystem::copy_file(dir.Path(std::string("s/images/") + id + ".tif"), dir.Path(std::string("some/") + id + ".tif"));
  CliResult r = RunCli({"import", "colmap", dir.Path("colmap"), "--images", dir.Path("some"), "--out", dir.Path("c/scene.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 images"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("skipped 2 orientation(s) whose image is not in"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("v03.tif v04.tif"), std::string::npos) << r.out;
  EXPECT_EQ(io::ReadScene(dir.Path("c/scene.json")).images.size(), 3u);
  r = RunCli({"import", "colmap", dir.Path("colmap"), "--images", dir.Path("some"), "--out", dir.Path("d/scene.json"),
              "--strict"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("v03.tif: no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.Path("d/scene.json")));

  // A failed import over the existing scene c: nothing of c changes, nothing is left over.
  const std::string before = io::HashFile(dir.Path("c/scene.json"));
  const std::string cam_before = io::HashFile(dir.Path("c/cameras/v00.json"));
  r = RunCli({"import", "colmap", dir.Path("colmap"), "--images", dir.Path("s/images"), "--out", dir.Path("c/scene.json"),
              "--transform", "2,0,0,500000, 0,2,0,0, 0,0,2,0, 0,0,0,1", "--lidar", dir.Path("nope.las")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nope.las"), std::string::npos) << r.err;
  EXPECT_EQ(io::HashFile(dir.Path("c/scene.json")), before);
  EXPECT_EQ(io::HashFile(dir.Path("c/cameras/v00.json")), cam_before);
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir.Path("c")))
    EXPECT_EQ(e.path().string().find(".import-"), std::string::npos) << e.path();
  // A successful one replaces the scene whole: 5 cameras now, none of the old ones left.
  r = RunCli({"import", "colmap", dir.Path("colmap"), "--images", dir.Path("s/images"), "--out", dir.Path("c/scene.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(io::ReadScene(dir.Path("c/scene.json")).images.size(), 5u);
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.Path("c/cameras"))) ++files;
  EXPECT_EQ(files, 5);
  for (const auto& e : std::filesystem::directory_iterator(dir.Path("c")))
    EXPECT_EQ(e.path().string().find(".import-"), std::string::npos) << e.path();

  // The same image oriented twice.
  testing::NamedCameras twice = {cams[0], cams[0]};
  testing::WriteColmapModel(dir.Path("dup"), twice, "OPENCV", false);
  r = RunCli({"import", "colmap", dir.Path("dup"), "--images", dir.Path("s/images"), "--out", dir.Path("e/scene.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("oriented twice"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace dimkit::apps
