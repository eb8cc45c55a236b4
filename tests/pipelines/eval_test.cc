// pipelines/eval: the recipe of `dimkit eval` and `eval --dsm` called as a library, on rasters
// written here with known answers.
#include "pipelines/eval.h"

#include <cmath>

#include <gtest/gtest.h>

#include "io/dsm_io.h"
#include "io/raster_io.h"
#include "tests/test_util.h"

namespace dimkit::pipelines {
namespace {

GeoReference Geo(double x0, double y0, double res) {
  GeoReference g;
  g.transform = {x0, res, 0, y0, 0, -res};
  g.crs_wkt = io::CrsWkt("EPSG:32631", "test");
  return g;
}

// A georeferenced prediction on another grid, with 0 as "no data" (--zero-invalid): the zeros
// must leave the prediction before it is resampled onto the GT grid, so that no bilinear
// neighbourhood mixes them in. Every valid value is 10, as is the GT: a clean-then-resample
// evaluation finds no error at all; resampling the raw values first turns each zero's four
// neighbours into 7.5 or so.
TEST(EvalPipeline, ZeroInvalidLeavesThePredictionBeforeItIsResampled) {
  testing::ScratchDir dir;
  RasterF gt(40, 40, 10.0f);
  gt.SetGeo(Geo(500000, 4800000, 1));
  RasterF pred(40, 40, 10.0f);
  for (size_t i = 0; i < pred.Size(); i += 7) pred.Data()[i] = 0;
  pred.SetGeo(Geo(500000 - 0.5, 4800000 + 0.5, 1));  // half a cell off: every value is interpolated
  io::WriteFloatGeoTiff(dir.Path("gt.tif"), gt);
  io::WriteFloatGeoTiff(dir.Path("pred.tif"), pred);
  EvalOptions o;
  o.pred = dir.Path("pred.tif");
  o.gt = dir.Path("gt.tif");
  o.options.gsd = 1;
  o.options.zero_invalid = true;
  o.json_out = dir.Path("eval.json");
  const EvalResult r = RunEval(o);
  EXPECT_TRUE(r.json["inputs"]["pred_resampled_to_gt_grid"].get<bool>());
  const eval::Metrics& m = r.metrics.Headline();
  ASSERT_TRUE(m.mae.has_value());
  EXPECT_LT(*m.mae, 1e-6);
  EXPECT_GT(m.n_evaluated, 1500);
  // Every evaluated pixel within 1 GSD: resampling the raw values first put 56 % of them 2.5 m
  // or more off (D_1xGSD 44.19 %), outliers that the MAE over inliers alone does not show.
  EXPECT_NEAR(m.d[0], 100, 1e-9);
  // The error map and the JSON came from the same clean values.
  EXPECT_TRUE(std::filesystem::exists(dir.Path("eval.json")));
}

// --pred-scale on DSMs: applied once, as the prediction is read (it was applied a second time by
// the metrics, halving heights stored at 2x).
TEST(EvalPipeline, DsmScalesApplyOnce) {
  testing::ScratchDir dir;
  RasterF gt(60, 60), pred(60, 60);
  for (int j = 0; j < 60; ++j)
    for (int i = 0; i < 60; ++i) {
      gt.At(i, j) = float(100 + 0.3 * i + 0.2 * j + 2 * std::sin(i / 5.0) * std::cos(j / 7.0));
      pred.At(i, j) = 2 * gt.At(i, j);  // stored in half metres
    }
  gt.SetGeo(Geo(500000, 4800000, 2));
  pred.SetGeo(Geo(500000, 4800000, 2));
  io::WriteFloatGeoTiff(dir.Path("gt.tif"), gt);
  io::WriteFloatGeoTiff(dir.Path("pred.tif"), pred);
  EvalOptions o;
  o.dsm = true;
  o.no_coregister = true;
  o.pred = dir.Path("pred.tif");
  o.gt = dir.Path("gt.tif");
  o.options.pred_scale = 2;
  const EvalResult r = RunEval(o);
  const eval::Metrics& m = r.metrics.Headline();
  ASSERT_TRUE(m.mae.has_value());
  EXPECT_LT(*m.mae, 1e-4);
  EXPECT_NEAR(m.completeness, 100, 1e-9);
}

TEST(EvalPipeline, OptionsAreCheckedBeforeAnyFileIsRead) {
  EvalOptions o;
  o.pred = "nowhere/p.tif";
  o.gt = "nowhere/g.tif";
  EXPECT_INPUT_ERROR(RunEval(o), "--gsd");
  o.options.gsd = 0.1;
  o.diff_out = "d.tif";
  EXPECT_INPUT_ERROR(RunEval(o), "need --dsm");
  o.diff_out.clear();
  o.tags = {"novalue"};
  EXPECT_INPUT_ERROR(RunEval(o), "--tag", "KEY=VALUE");
}

}  // namespace
}  // namespace dimkit::pipelines
