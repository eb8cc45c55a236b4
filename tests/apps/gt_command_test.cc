#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pipelines/gt.h"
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

// Quality bounds one view's GT must meet against the exact truth.
struct QualityBounds {
  double hidden_removed, visible_kept, nmad_m, over_half_m, coverage;
  int zbuffer_factor;  // hidden points in the sparse GT x this < the z-buffer's
  bool beats_zbuffer_dense;  // fewer pixels off by > 0.5 m than the z-buffer
};

// `dimkit gt --report` (true cameras) into `out_dir`, every view checked against `b`.
void ExpectQuality(const std::string& truth_scene, const std::string& out_dir, const QualityBounds& b) {
  pipelines::GtOptions a;
  a.scene = truth_scene;
  a.out = out_dir;
  a.report = true;
  const auto quality = pipelines::RunGt(a).quality;
  ASSERT_EQ(quality.size(), 5u);
  for (const auto& [id, q] : quality) {
    SCOPED_TRACE(id);
    EXPECT_GE(q.HiddenRemovedPct(), b.hidden_removed);
    EXPECT_GE(q.VisibleKeptPct(), b.visible_kept);
    EXPECT_LE(q.dense.nmad_m, b.nmad_m);
    EXPECT_LE(q.dense.over_half_m_pct, b.over_half_m);
    EXPECT_GE(q.dense.coverage_pct, b.coverage);
    // The filter's value: far fewer hidden points in the sparse GT than a naive z-buffer.
    EXPECT_LT(q.sparse_hidden * b.zbuffer_factor, q.zbuffer_hidden + 1);
    // (Coverage is not compared: the z-buffer triangulates more points, hidden ones included,
    // and so covers about as much, wrongly in places.)
    if (b.beats_zbuffer_dense) {
      EXPECT_LT(q.dense.over_half_m_pct, q.zbuffer_dense.over_half_m_pct);
    }
  }
}

// Quality against the exact truth of a synthetic scene (true cameras). The tiny scene is
// coarser than the default one (16 cm GSD, 6 pts/m^2), so thresholds are a little looser than
// the figures docs/gt.md quotes for the default scene.
TEST(GtCommand, QualityAgainstTruthOnTheTinyScene) {
  testing::ScratchDir dir;
  const std::string scene = TinyScene(dir);
  ExpectQuality(scene + "/truth/scene.json", dir.Path("gt"), {90.0, 95.0, 0.03, 2.5, 85.0, 3, false});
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
// Every view meets them; visible kept is held to what dimkit reaches (97.9 % and up), so that a
// regression fails here.
TEST(GtCommand, QualityAgainstTruthOnTheDefaultScene) {
  testing::ScratchDir dir;
  ExpectQuality(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/scene.json", dir.Path("gt"),
                {98.0, 97.5, 0.03, 1.0, 95.0, 10, true});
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

namespace dimkit::apps {
namespace {

// A block whose Lidar comes as 25 m tiles: each image reads only the tiles its viewing volume
// meets (gt.json lists them), and the GT equals the one computed from every tile.
TEST(GtCommand, TiledLidarReadsOnlyTheTilesAnImageNeeds) {
  testing::ScratchDir dir;
  nlohmann::json config = io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json");
  config["lidar"]["tile_m"] = 25;
  io::WriteJsonFile(dir.Path("tiled.json"), config);
  ASSERT_EQ(testing::RunCli({"synth", "--config", dir.Path("tiled.json"), "--out", dir.Path("s")}).code, 0);
  const Scene s = io::ReadScene(dir.Path("s/scene.json"));
  ASSERT_GE(s.lidar.size(), 9u);
  ASSERT_EQ(testing::RunCli({"gt", dir.Path("s/scene.json"), "--out", dir.Path("sel"), "-q"}).code, 0);
  ASSERT_EQ(testing::RunCli({"gt", dir.Path("s/scene.json"), "--out", dir.Path("all"), "--all-tiles", "-q"}).code, 0);
  const nlohmann::json sel = io::ReadJsonFile(dir.Path("sel/gt.json"));
  size_t skipped = 0;
  for (const auto& im : sel["images"]) {
    const std::string id = im["id"];
    skipped += im["lidar_tiles_skipped"].get<size_t>();
    EXPECT_EQ(im["lidar_tiles"].size() + im["lidar_tiles_skipped"].get<size_t>(), s.lidar.size());
    const RasterF a = io::ReadFloatRaster(dir.Path("sel/" + id + "/depth.tif"));
    const RasterF b = io::ReadFloatRaster(dir.Path("all/" + id + "/depth.tif"));
    size_t differ = 0;
    for (size_t i = 0; i < a.Size(); ++i) differ += !(a.Data()[i] == b.Data()[i] || (!IsValid(a.Data()[i]) && !IsValid(b.Data()[i])));
    EXPECT_EQ(differ, 0u) << id;
  }
  EXPECT_GT(skipped, s.lidar.size());  // several images skip several tiles
}

}  // namespace
}  // namespace dimkit::apps
