#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

TEST(EvalCommand, JsonHoldsEveryMetricsMdKey) {
  testing::ScratchDir dir;
  RasterF g(50, 40, 100.0f), p(50, 40, 100.02f);
  p.At(3, 3) = 150;  // an outlier
  p.At(4, 4) = kInvalidDepth;
  io::WriteFloatGeoTiff(dir.Path("g.tif"), g);
  io::WritePfm(dir.Path("p.pfm"), p);
  Mask m(50, 40, 255);
  m.At(0, 0) = 0;
  io::WriteImage8(dir.Path("m.png"), m);
  const auto r = RunCli({"eval", "--pred", dir.Path("p.pfm"), "--gt", dir.Path("g.tif"), "--gsd",
                         "0.08", "--mask", "roofs=" + dir.Path("m.png"), "--mask", dir.Path("m.png"),
                         "--json", dir.Path("out/run.json"), "--label", "test", "--tag", "views=5",
                         "--error-map", dir.Path("err.png"), "--hillshade", dir.Path("hs.png"),
                         "--histogram", dir.Path("h.csv")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = io::ReadJsonFile(dir.Path("out/run.json"));
  for (const char* k : {"mae", "sigma", "sigma_abs", "bias", "median", "nmad", "rmse", "d_1",
                        "d_1.5", "d_2", "d_3", "d_5", "completeness", "coverage", "n_evaluated",
                        "n_inliers"})
    EXPECT_TRUE(j["metrics"].contains(k)) << k;
  EXPECT_EQ(j["gsd"], 0.08);
  EXPECT_EQ(j["inlier_threshold"], 1.5);
  EXPECT_EQ(j["metrics"]["n_evaluated"], 50 * 40 - 1);
  EXPECT_EQ(j["metrics"]["n_inliers"], 50 * 40 - 3);
  EXPECT_NEAR(j["metrics"]["bias"].get<double>(), 0.02, 1e-5);
  EXPECT_TRUE(j["by_mask"].contains("roofs"));
  EXPECT_TRUE(j["by_mask"].contains("m"));  // the file stem names an unnamed mask
  EXPECT_EQ(j["tags"]["views"], "5");
  for (const char* f : {"err.png", "hs.png", "h.csv"}) EXPECT_TRUE(fs::exists(dir.Path(f))) << f;
  EXPECT_NE(r.out.find("mae"), std::string::npos);
}

TEST(EvalCommand, BadInputExitsTwoAndWritesNothing) {
  testing::ScratchDir dir;
  io::WriteFloatGeoTiff(dir.Path("a.tif"), RasterF(10, 10, 1.0f));
  io::WriteFloatGeoTiff(dir.Path("b.tif"), RasterF(10, 11, 1.0f));
  io::WriteFloatGeoTiff(dir.Path("nan.tif"), RasterF(10, 10, kInvalidDepth));
  auto eval = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"eval", "--json", dir.Path("o.json"), "--gsd", "0.1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunCli(args);
  };
  auto r = eval({"--pred", dir.Path("a.tif"), "--gt", dir.Path("b.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("sizes must match"), std::string::npos) << r.err;
  r = eval({"--pred", dir.Path("a.tif"), "--gt", dir.Path("nan.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no evaluated pixel"), std::string::npos) << r.err;
  r = eval({"--pred", dir.Path("a.tif"), "--gt", dir.Path("a.tif"), "--mask", dir.Path("b.tif")});
  EXPECT_EQ(r.code, 2);
  r = eval({"--pred", dir.Path("missing.tif"), "--gt", dir.Path("a.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.tif"), std::string::npos);
  r = RunCli({"eval", "--pred", dir.Path("a.tif"), "--gt", dir.Path("a.tif"), "--gsd", "-1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--gsd"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.Path("o.json")));
}

TEST(EvalCommand, GeoreferencedGridsAreResampledAndCrsChecked) {
  testing::ScratchDir dir;
  RasterF g(20, 20, 0.0f), p(22, 22, 0.0f);
  for (int v = 0; v < 20; ++v) for (int u = 0; u < 20; ++u) g.At(u, v) = static_cast<float>(u);
  // The prediction grid starts one pixel further west: its column k is GT column k - 1.
  for (int v = 0; v < 22; ++v) for (int u = 0; u < 22; ++u) p.At(u, v) = static_cast<float>(u - 1);
  GeoReference gg, pg;
  gg.transform = {1000, 1, 0, 2000, 0, -1};
  pg.transform = {999, 1, 0, 2001, 0, -1};
  gg.crs_wkt = pg.crs_wkt = R"(PROJCS["WGS 84 / UTM zone 31N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",3],PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],PARAMETER["false_northing",0],UNIT["metre",1],AUTHORITY["EPSG","32631"]])";
  g.SetGeo(gg);
  p.SetGeo(pg);
  io::WriteFloatGeoTiff(dir.Path("g.tif"), g);
  io::WriteFloatGeoTiff(dir.Path("p.tif"), p);
  auto r = RunCli({"eval", "--pred", dir.Path("p.tif"), "--gt", dir.Path("g.tif"), "--gsd", "1",
                   "--json", dir.Path("o.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = io::ReadJsonFile(dir.Path("o.json"));
  EXPECT_TRUE(j["inputs"]["pred_resampled_to_gt_grid"].get<bool>());
  EXPECT_NEAR(j["metrics"]["mae"].get<double>(), 0.0, 1e-6);
  pg.crs_wkt = R"(GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]])";
  p.SetGeo(pg);
  io::WriteFloatGeoTiff(dir.Path("p2.tif"), p);
  r = RunCli({"eval", "--pred", dir.Path("p2.tif"), "--gt", dir.Path("g.tif"), "--gsd", "1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("different CRS"), std::string::npos) << r.err;
}

// Middlebury v2: the published PatchMatch result against the ground truth, through masks stored
// as palette PNGs, must give the bad-pixel rates the Middlebury site publishes (to 0.01 points).
TEST(EvalCommand, MiddleburyPublishedBadPixelRates) {
  const std::string root = testing::SharedPath("data/middlebury");
  DIMKIT_SKIP_WITHOUT(root, "data/middlebury");
  testing::ScratchDir dir;
  struct Case { const char* scene; const char* scale; double nonocc, all, disc; };
  for (const Case& c : {Case{"tsukuba", "16", 2.09, 2.33, 9.31}, Case{"venus", "8", 0.21, 0.39, 2.62}}) {
    const std::string s = root + "/" + c.scene + "/";
    const auto r = RunCli({"eval", "--pred", s + "alg117.png", "--gt", s + "groundtruth.png",
                           "--gsd", "1", "--threshold", "1000", "--gt-scale", c.scale,
                           "--pred-scale", c.scale, "--zero-invalid", "--mask-min", "255",
                           "--mask", "nonocc=" + s + "nonocc.png", "--mask", "all=" + s + "all.png",
                           "--mask", "disc=" + s + "disc.png", "--json", dir.Path("mb.json")});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = io::ReadJsonFile(dir.Path("mb.json"));
    auto bad = [&](const char* m) { return 100 - j["by_mask"][m]["d_1"].get<double>(); };
    EXPECT_NEAR(bad("nonocc"), c.nonocc, 0.005) << c.scene;
    EXPECT_NEAR(bad("all"), c.all, 0.005) << c.scene;
    EXPECT_NEAR(bad("disc"), c.disc, 0.005) << c.scene;
  }
}

TEST(ReportCommand, TableCurvesDeterminismAndBadInput) {
  testing::ScratchDir dir;
  RasterF g(30, 30, 50.0f);
  io::WriteFloatGeoTiff(dir.Path("g.tif"), g);
  for (int k = 0; k < 3; ++k) {
    RasterF p(30, 30, 50.0f + 0.01f * (k + 1));
    io::WriteFloatGeoTiff(dir.Path(StrCat("p", k, ".tif")), p);
    ASSERT_EQ(RunCli({"eval", "--pred", dir.Path(StrCat("p", k, ".tif")), "--gt", dir.Path("g.tif"),
                      "--gsd", "0.08", "--label", StrCat("method", k), "--tag",
                      StrCat("views=", k < 2 ? 3 : 5), "--error-map", dir.Path(StrCat("e", k, ".png")),
                      "--json", dir.Path(StrCat("r", k, ".json"))}).code, 0);
  }
  const std::vector<std::string> runs = {dir.Path("r0.json"), dir.Path("r1.json"), dir.Path("r2.json")};
  std::vector<std::string> args = {"report", "--out", dir.Path("rep")};
  args.insert(args.end(), runs.begin(), runs.end());
  ASSERT_EQ(RunCli(args).code, 0);
  const std::string html = io::ReadTextFile(dir.Path("rep/report.html"));
  const std::string md = io::ReadTextFile(dir.Path("rep/report.md"));
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(html.find("http"), html.find("http://www.w3.org/2000/svg"));  // no network reference
  EXPECT_NE(md.find("| method0 | 3 | **0.0100**"), std::string::npos) << md;  // best in views=3
  EXPECT_NE(md.find("| method2 | 5 | **0.0300**"), std::string::npos) << md;  // alone in views=5
  EXPECT_NE(io::ReadTextFile(dir.Path("rep/results.csv")).find("tag:views"), std::string::npos);
  // Same inputs, same bytes.
  args[2] = dir.Path("rep2");
  ASSERT_EQ(RunCli(args).code, 0);
  EXPECT_EQ(io::ReadTextFile(dir.Path("rep2/report.html")), html);
  // Not an eval result: exit 2, nothing written.
  std::ofstream(dir.Path("x.json")) << R"({"metrics": 3})";
  const auto bad = RunCli({"report", "--out", dir.Path("rep3"), dir.Path("r0.json"), dir.Path("x.json")});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("x.json"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.Path("rep3")));
}

}  // namespace
}  // namespace dimkit
