#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "apps/gt_report.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

std::string TinyScene(const testing::ScratchDir& dir) {
  const std::string out = dir.Path("scene");
  EXPECT_EQ(RunCli({"synth", "--out", out, "--config",
                    std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"}).code, 0);
  return out;
}

// Quality against the exact truth of a synthetic scene (true cameras). The tiny scene is
// coarser than the default one (16 cm GSD, 6 pts/m^2), so thresholds are a little looser than
// the figures docs/gt.md quotes for the default scene.
TEST(GtCommand, QualityAgainstTruthOnTheTinyScene) {
  testing::ScratchDir dir;
  const std::string scene = TinyScene(dir);
  apps::GtRunArgs a;
  a.scene = scene + "/truth/scene.json";
  a.out = dir.Path("gt");
  a.report = true;
  std::ostringstream out;
  const apps::GtRunSummary s = apps::RunGt(a, out, out);
  ASSERT_EQ(s.quality.size(), 5u);
  for (const auto& [id, q] : s.quality) {
    SCOPED_TRACE(id);
    EXPECT_GE(q.HiddenRemovedPct(), 90.0);
    EXPECT_GE(q.VisibleKeptPct(), 95.0);
    EXPECT_LE(q.dense.nmad_m, 0.03);
    EXPECT_LE(q.dense.over_half_m_pct, 2.5);
    EXPECT_GE(q.dense.coverage_pct, 85.0);
    // The filter's value: far fewer hidden points in the sparse GT than a naive z-buffer.
    EXPECT_LT(q.sparse_hidden * 3, q.zbuffer_hidden + 1);
  }
  for (const char* f : {"v00/depth.tif", "v00/depth_sparse.tif", "v00/source.tif", "v00/visibility.json",
                        "gt.json", "report.md", "report.json"})
    EXPECT_TRUE(fs::exists(dir.Path("gt/") + f)) << f;
  const auto vis = io::ReadJsonFile(dir.Path("gt/v00/visibility.json"));
  for (const char* k : {"projected", "kept", "removed_as_hidden"}) EXPECT_TRUE(vis.contains(k)) << k;
  const auto info = io::ReadRasterInfo(dir.Path("gt/v00/source.tif"));
  EXPECT_EQ(info.type, "Byte");
}

// The figures on the default scene (the embedded sample's truth, true cameras). Goals:
// hidden removed >= 98 %, visible kept >= 90 %, NMAD <= 3 cm, > 0.5 m on <= 1 %, coverage >= 95 %.
// The bounds below are what dimkit reaches on every view (docs/gt.md says where and why the
// first and last goals are missed by a few tenths), so that a regression fails here.
TEST(GtCommand, QualityAgainstTruthOnTheDefaultScene) {
  testing::ScratchDir dir;
  apps::GtRunArgs a;
  a.scene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/scene.json";
  a.out = dir.Path("gt");
  a.report = true;
  std::ostringstream out;
  const apps::GtRunSummary s = apps::RunGt(a, out, out);
  ASSERT_EQ(s.quality.size(), 5u);
  for (const auto& [id, q] : s.quality) {
    SCOPED_TRACE(id);
    EXPECT_GE(q.HiddenRemovedPct(), 97.5);
    EXPECT_GE(q.VisibleKeptPct(), 97.5);
    EXPECT_LE(q.dense.nmad_m, 0.03);
    EXPECT_LE(q.dense.over_half_m_pct, 1.0);
    EXPECT_GE(q.dense.coverage_pct, 94.0);
    EXPECT_LT(q.sparse_hidden * 10, q.zbuffer_hidden + 1);
    EXPECT_LT(q.dense.over_half_m_pct, q.zbuffer_dense.over_half_m_pct);
    EXPECT_GT(q.dense.coverage_pct, q.zbuffer_dense.coverage_pct);
  }
}

TEST(GtCommand, BadInputsAndEmptyImages) {
  testing::ScratchDir dir;
  const std::string scene = TinyScene(dir);
  Scene s = io::ReadScene(scene + "/scene.json");
  // A camera that does not match its image.
  auto cam = io::ReadCamera(s.images[0].camera_path, s.crs);
  const auto* p = dynamic_cast<const PinholeCamera*>(cam.get());
  io::WritePinholeCamera(dir.Path("small.json"), PinholeCamera(p->Width() / 2, p->Height(), p->fx(), p->fy(),
                                                               p->cx(), p->cy(), {}, p->rotation(), p->center()));
  Scene bad = s;
  bad.images[0].camera_path = dir.Path("small.json");
  io::WriteScene(dir.Path("bad_camera.json"), bad);
  auto r = RunCli({"gt", dir.Path("bad_camera.json"), "--out", dir.Path("o1")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("small.json"), std::string::npos) << r.err;
  // Missing Lidar.
  Scene nolidar = s;
  nolidar.lidar = {dir.Path("nope.las")};
  io::WriteScene(dir.Path("no_lidar.json"), nolidar);
  r = RunCli({"gt", dir.Path("no_lidar.json"), "--out", dir.Path("o2")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nope.las"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.Path("o1")) || fs::exists(dir.Path("o2")));
  // Options out of range.
  EXPECT_EQ(RunCli({"gt", scene + "/scene.json", "--out", dir.Path("o3"), "--k", "1"}).code, 2);
  EXPECT_EQ(RunCli({"gt", scene + "/scene.json", "--out", dir.Path("o3"), "--images", "zz"}).code, 2);
  // A camera looking away from the Lidar: empty GT and a warning, not a crash.
  Eigen::Matrix3d up;
  up << 1, 0, 0, 0, 1, 0, 0, 0, 1;  // z forward = world up: sees only sky
  io::WritePinholeCamera(dir.Path("sky.json"), PinholeCamera(p->Width(), p->Height(), p->fx(), p->fy(),
                                                             p->cx(), p->cy(), {}, up, p->center()));
  Scene sky = s;
  sky.images[0].camera_path = dir.Path("sky.json");
  io::WriteScene(dir.Path("sky_scene.json"), sky);
  r = RunCli({"gt", dir.Path("sky_scene.json"), "--out", dir.Path("o4"), "--images", s.images[0].id});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = io::ReadJsonFile(dir.Path("o4/gt.json"));
  EXPECT_FALSE(summary["images"][0]["warnings"].empty());
  // The warning also reaches the command's error stream (not the process's stderr directly).
  EXPECT_NE(r.err.find("warning: image " + s.images[0].id), std::string::npos) << r.err;
  const auto info = io::ReadRasterInfo(dir.Path("o4/") + s.images[0].id + "/depth.tif");
  EXPECT_EQ(info.width, p->Width());
}

}  // namespace
}  // namespace dimkit
