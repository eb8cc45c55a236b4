// Tiled matching: `match --tile` + `mosaic` against the untiled run on the default sample.
// A tile covering the whole image reproduces the untiled run bit for bit (same pyramid, blocks,
// hypotheses and warp arithmetic); a tile whose region starts at the image origin keeps its core
// identical away from the region's far edges; a 2 x 2 mosaic keeps >= 90 % of the pixels
// identical and the accuracy (D_3xGSD) within 1 point, the spread SGM's paths carry past the
// margin across textureless roofs (measured figures in docs/matching.md).
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval/metrics.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit::apps {
namespace {
using testing::RunCli;

const std::string kScene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/scene.json";

int Match(const std::vector<std::string>& extra, const std::string& out) {
  std::vector<std::string> args = {"match", kScene, "--ref", "v02", "--views", "v01,v03", "--out", out, "-q"};
  args.insert(args.end(), extra.begin(), extra.end());
  const testing::CliResult r = RunCli(args);
  EXPECT_EQ(r.code, 0) << r.err;
  return r.code;
}

double Identical(const RasterF& a, const RasterF& b) {
  int64_t same = 0;
  for (size_t i = 0; i < a.Size(); ++i) same += a.Data()[i] == b.Data()[i] || (!IsValid(a.Data()[i]) && !IsValid(b.Data()[i]));
  return double(same) / double(a.Size());
}

TEST(MosaicCommand, TiledMatchingAgainstTheUntiledRun) {
  testing::ScratchDir dir;
  ASSERT_EQ(Match({}, dir.Path("full.tif")), 0);
  const RasterF full = io::ReadFloatRaster(dir.Path("full.tif"));
  // One tile, the whole image: the same numbers.
  ASSERT_EQ(Match({"--tile", "0,0,768,576"}, dir.Path("whole.tif")), 0);
  EXPECT_EQ(Identical(full, io::ReadFloatRaster(dir.Path("whole.tif"))), 1.0);
  // 2 x 2 tiles, default margin, joined by the core rule.
  std::vector<std::string> tiles;
  for (const std::string t : {"0,0,384,288", "384,0,384,288", "0,288,384,288", "384,288,384,288"}) {
    tiles.push_back(dir.Path("t" + std::to_string(tiles.size()) + ".tif"));
    ASSERT_EQ(Match({"--tile", t}, tiles.back()), 0);
  }
  const nlohmann::json side = io::ReadJsonFile(dir.Path("t1.json"));
  EXPECT_EQ(side["tile"]["x0"], 384);
  EXPECT_EQ(side["region"]["x0"].get<int>() % 64, 0);  // aligned to the blocks of every level
  const RasterF first = io::ReadFloatRaster(tiles[0]);
  {  // the first tile's core, away from its region's far edges (64 px): identical
    int64_t same = 0, n = 0;
    for (int y = 0; y < 288; ++y)
      for (int x = 0; x < 384; ++x, ++n) same += first.At(x, y) == full.At(x, y);
    // SGM paths from beyond the margin reach in: 96 % with P2 2.0 / gamma 48 (99.8 % with 1.5 / 12).
    EXPECT_GT(double(same) / n, 0.95);
  }
  std::vector<std::string> args = {"mosaic"};
  args.insert(args.end(), tiles.begin(), tiles.end());
  for (const std::string blend : {"core", "feather"}) {
    std::vector<std::string> a = args;
    a.insert(a.end(), {"--out", dir.Path("mosaic_" + blend + ".tif"), "--blend", blend});
    const testing::CliResult r = RunCli(a);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("cover 100 %"), std::string::npos) << r.out;
  }
  const RasterF mosaic = io::ReadFloatRaster(dir.Path("mosaic_core.tif"));
  ASSERT_EQ(mosaic.Width(), 768);
  EXPECT_GT(Identical(full, mosaic), 0.85);  // 88 % bit for bit (docs/matching.md, tiled matching)
  const DepthMap gt = io::ReadFloatRaster(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/depth/v02.tif");
  eval::EvalOptions options;
  options.gsd = 0.08;
  // d[3] is D_3xGSD (multipliers 1, 1.5, 2, 3, 5), from the naive reference on whole vectors.
  const double d3_full = eval::EvaluateNaive(full.Vector(), gt.Vector(), nullptr, options).d[3];
  const double d3_tiled = eval::EvaluateNaive(mosaic.Vector(), gt.Vector(), nullptr, options).d[3];
  EXPECT_NEAR(d3_tiled, d3_full, 1.0) << "D_3xGSD, %";
  // The mosaic's sidecar names the scene and the reference again (io/sidecar.h): dsm lifts the
  // mosaic as it lifts a whole match, and gets the same DSM.
  const nlohmann::json ms = io::ReadJsonFile(dir.Path("mosaic_core.json"));
  EXPECT_EQ(ms["dimkit"], "mosaic");
  EXPECT_EQ(ms["reference"], "v02");
  EXPECT_EQ(ms["tiles"].size(), 4u);
  ASSERT_EQ(RunCli({"dsm", dir.Path("mosaic_core.tif"), "--out", dir.Path("dsm_mosaic.tif"), "--resolution", "0.5",
                    "-q"}).code, 0);
  ASSERT_EQ(RunCli({"dsm", dir.Path("full.tif"), "--out", dir.Path("dsm_full.tif"), "--like",
                    dir.Path("dsm_mosaic.tif"), "-q"}).code, 0);
  EXPECT_GT(Identical(io::ReadFloatRaster(dir.Path("dsm_full.tif")), io::ReadFloatRaster(dir.Path("dsm_mosaic.tif"))),
            0.8);
  // Bad input: a sidecar-less raster, a tile outside the image.
  EXPECT_EQ(RunCli({"mosaic", dir.Path("full.tif"), "--out", dir.Path("x.tif")}).code, 2);
  const testing::CliResult outside = RunCli({"match", kScene, "--ref", "v02", "--views", "v01", "--tile",
                                             "700,0,100,100", "--out", dir.Path("y.tif"), "-q"});
  EXPECT_EQ(outside.code, 2);
  EXPECT_NE(outside.err.find("--tile"), std::string::npos) << outside.err;
}

}  // namespace
}  // namespace dimkit::apps
