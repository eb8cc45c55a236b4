// What each command writes, its reader reads: every kind of sidecar made through the pipelines
// on the tiny synthetic scene, read back with io/sidecar.h's strict reader for its kind.
#include <filesystem>

#include <gtest/gtest.h>

#include "io/sidecar.h"
#include "pipelines/coregister.h"
#include "pipelines/dsm.h"
#include "pipelines/eval.h"
#include "pipelines/export_pairs.h"
#include "pipelines/fuse.h"
#include "pipelines/gt.h"
#include "pipelines/match.h"
#include "pipelines/mosaic.h"
#include "pipelines/stereo.h"
#include "pipelines/synth.h"
#include "tests/test_util.h"

namespace dimkit::pipelines {
namespace {
namespace fs = std::filesystem;

TEST(Sidecars, EveryKindReadsBackStrictly) {
  testing::ScratchDir dir;
  SynthOptions synth;
  synth.out = dir.Path("scene");
  synth.config = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json";
  const std::string scene = RunSynth(synth).manifest;

  CoregisterOptions co;
  co.scene = scene;
  co.out = dir.Path("corrected/scene.json");
  co.report = dir.Path("corrected");
  RunCoregister(co);
  EXPECT_EQ(io::ReadSidecar(dir.Path("corrected/coregister.json"), {"coregister"})["dimkit"], "coregister");

  GtOptions gt;
  gt.scene = scene;
  gt.out = dir.Path("gt");
  gt.images = {"v01", "v02"};
  const GtResult g = RunGt(gt);
  EXPECT_EQ(io::ReadSidecar(g.summary, {"gt"})["images"].size(), 2u);

  MatchOptions m;
  m.scene = scene;
  m.ref = "v02";
  m.out = dir.Path("v02.tif");
  m.plan.selection.count = 2;
  const MatchResult mr = RunMatch(m);
  const io::MapSidecar ms = io::ReadMapSidecar(mr.sidecar);
  EXPECT_EQ(ms.command, "match");
  EXPECT_EQ(ms.reference, "v02");
  EXPECT_EQ(fs::path(ms.scene), fs::absolute(scene));

  // Two tiles of the same match, joined: the mosaic's sidecar is a map sidecar too.
  std::vector<std::string> tiles;
  for (const int x0 : {0, 96}) {
    MatchOptions mt = m;
    mt.out = dir.Path("tile_" + std::to_string(x0) + ".tif");
    mt.plan.tile = matching::TileRequest{x0, 0, 96, 144};
    tiles.push_back(RunMatch(mt).out);
    EXPECT_TRUE(io::ReadMapSidecar(io::SidecarPath(tiles.back())).tile.has_value());
  }
  MosaicOptions mo;
  mo.tiles = tiles;
  mo.out = dir.Path("mosaic.tif");
  const io::MapSidecar mos = io::ReadMapSidecar(RunMosaic(mo).sidecar);
  EXPECT_EQ(mos.command, "mosaic");
  EXPECT_EQ(mos.reference, "v02");

  FuseOptions fu;
  fu.scene = scene;
  fu.ref = "v02";
  fu.out = dir.Path("fused.tif");
  fu.plan.selection.count = 2;
  EXPECT_EQ(io::ReadMapSidecar(RunFuse(fu).sidecar).command, "fuse");

  ExportPairsOptions ex;
  ex.scene = scene;
  ex.gt_dir = dir.Path("gt");
  ex.images = {"v01", "v02"};
  ex.out = dir.Path("pairs");
  ex.options.tile = 128;
  ex.options.tile_overlap = 32;
  RunExportPairs(ex);
  const nlohmann::json exported = io::ReadSidecar(dir.Path("pairs/export.json"), {"export-pairs"});
  ASSERT_FALSE(exported["pairs"].empty());
  const std::string pair = exported["pairs"][0]["pair"].get<std::string>();
  const fs::path t0 = *fs::directory_iterator(dir.Path("pairs/" + pair));

  StereoOptions st;
  st.left = (t0 / "left.tif").string();
  st.right = (t0 / "right.tif").string();
  st.out = dir.Path("disparity.tif");
  st.disparities = {-16, 48};
  EXPECT_EQ(io::ReadMapSidecar(RunStereo(st).sidecar).command, "stereo");

  DsmOptions ds;
  ds.maps = {mr.out};
  ds.out = dir.Path("dsm.tif");
  ds.resolution = 0.5;
  EXPECT_EQ(io::ReadSidecar(RunDsm(ds).sidecar, {"dsm"})["source"], "maps");
  DsmOptions dm = ds;
  dm.maps = {mo.out};  // the mosaic, lifted through the scene and image its sidecar names
  dm.out = dir.Path("dsm_mosaic.tif");
  EXPECT_EQ(io::ReadSidecar(RunDsm(dm).sidecar, {"dsm"})["maps"][0]["reference"], "v02");

  EvalOptions ev;
  ev.pred = mr.out;
  ev.gt = dir.Path("gt/v02/depth.tif");
  ev.options.gsd = 0.16;
  ev.json_out = dir.Path("v02.eval.json");
  RunEval(ev);
  EXPECT_TRUE(io::ReadSidecar(ev.json_out, {"eval"})["metrics"].contains("mae"));
  // A sidecar of another kind is refused where a map's is expected.
  EXPECT_INPUT_ERROR(io::ReadMapSidecar(ev.json_out), "a sidecar of 'eval'");
}

}  // namespace
}  // namespace dimkit::pipelines
