// dimkit dsm and dimkit eval --dsm: synthetic scenes against their exact DSM, a known shift
// recovered, the metrics against plain eval's, bad input; real data (SRTM of Ventoux, the
// Pleiades Ventoux pair against SRTM + EGM96) when ../shared is present.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/map_grid.h"
#include "core/error.h"
#include "io/atomic_file.h"
#include "io/dsm_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "sim/synth_options.h"
#include "sim/true_dsm.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::RunCli;

// The tiny synthetic scene once for the suite (synth takes a few seconds).
class DsmCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::ScratchDir;
    ASSERT_EQ(RunCli({"synth", "--out", dir_->Path("scene"), "--config",
                      std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"})
                  .code,
              0);
    const json j = io::ReadJsonFile(dir_->Path("scene/synth.json"));
    options_ = new sim::SynthOptions(sim::SynthOptionsFromJson(j["config"], "synth.json"));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete options_;
  }
  // A grid inside the city (away from its rim, which the Lidar strips may not cover).
  static MapGrid Grid(double res) {
    MapGrid g = sim::CityGrid(*options_, res);
    const int margin = static_cast<int>(std::lround(10 / res));
    g.x0 += margin * res;
    g.y0 -= margin * res;
    g.width -= 2 * margin;
    g.height -= 2 * margin;
    g.crs_wkt = io::CrsWkt(options_->crs, "test");
    return g;
  }
  static std::string Bounds(const MapGrid& g) {
    std::ostringstream s;
    s << std::setprecision(17) << g.MinX() << "," << g.MinY() << "," << g.MaxX() << "," << g.MaxY();
    return s.str();
  }
  static testing::ScratchDir* dir_;
  static sim::SynthOptions* options_;
};
testing::ScratchDir* DsmCommand::dir_ = nullptr;
sim::SynthOptions* DsmCommand::options_ = nullptr;

struct Agreement {
  int64_t both = 0, only_truth = 0;
  double median_abs = 0, within = 0;  // within `tol`, percent of `both`
};

Agreement Compare(const RasterF& a, const RasterF& truth, double tol) {
  std::vector<float> e;
  Agreement r;
  for (size_t i = 0; i < a.Size(); ++i) {
    if (!IsValid(truth.Data()[i])) continue;
    if (!IsValid(a.Data()[i])) {
      ++r.only_truth;
      continue;
    }
    e.push_back(std::abs(a.Data()[i] - truth.Data()[i]));
  }
  r.both = static_cast<int64_t>(e.size());
  if (e.empty()) return r;
  int64_t in = 0;
  for (float v : e) in += v <= tol;
  r.within = 100.0 * in / e.size();
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  r.median_abs = e[e.size() / 2];
  return r;
}

TEST_F(DsmCommand, LidarDsmMatchesTheExactDsm) {
  const MapGrid g = Grid(0.5);
  const RasterF truth = sim::TrueDsm(*options_, g);
  const auto r = RunCli({"dsm", "--lidar", dir_->Path("scene/lidar"), "--out", dir_->Path("lidar.tif"),
                         "--resolution", "0.5", "--bounds", Bounds(g), "--crs", options_->crs, "--fill", "3", "--count",
                         dir_->Path("lidar_count.tif")});
  ASSERT_EQ(r.code, 0) << r.err;
  const RasterF dsm = io::ReadFloatRaster(dir_->Path("lidar.tif"));
  ASSERT_EQ(dsm.Width(), g.width);
  ASSERT_EQ(dsm.Height(), g.height);
  const io::RasterInfo info = io::ReadRasterInfo(dir_->Path("lidar.tif"));
  ASSERT_TRUE(info.geo.has_value());
  EXPECT_DOUBLE_EQ(info.geo->transform[0], g.x0);
  EXPECT_DOUBLE_EQ(info.geo->transform[3], g.y0);
  EXPECT_TRUE(io::SameCrs(info.geo->crs_wkt, g.crs_wkt));
  const Agreement a = Compare(dsm, truth, 0.25);
  // Highest return of 6 pulses / m2 on 0.25 m2 cells: roofs and ground within the Lidar's noise,
  // edges and crowns off by a cell.
  EXPECT_LT(a.median_abs, 0.08) << a.median_abs;
  EXPECT_GT(a.within, 85) << a.within;
  EXPECT_GT(a.both, 0.97 * (a.both + a.only_truth));
  const json j = io::ReadJsonFile(dir_->Path("lidar.json"));
  EXPECT_EQ(j["statistic"], "max");
  EXPECT_GT(j["fill"]["cells_filled"].get<int64_t>(), 0);
  EXPECT_NE(j["grid"]["convention"].get<std::string>().find("corner"), std::string::npos);
  // The fill cannot make a cell no pulse reached: holes left are the count's zeros minus the filled.
  const RasterF count = io::ReadFloatRaster(dir_->Path("lidar_count.tif"));
  int64_t empty = 0, nan = 0;
  for (size_t i = 0; i < count.Size(); ++i) empty += count.Data()[i] == 0, nan += !IsValid(dsm.Data()[i]);
  EXPECT_EQ(empty - nan, j["fill"]["cells_filled"].get<int64_t>());
}

TEST_F(DsmCommand, DepthMapDsmMatchesTheExactDsm) {
  const MapGrid g = Grid(0.5);
  const RasterF truth = sim::TrueDsm(*options_, g);
  // The exact depth of v00 through its true camera: what a perfect matcher would give.
  const auto r = RunCli({"dsm", dir_->Path("scene/truth/depth/v00.tif"), "--scene", dir_->Path("scene/truth/scene.json"),
                         "--ref", "v00", "--out", dir_->Path("v00_dsm.tif"), "--resolution", "0.5", "--bounds",
                         Bounds(g), "--spread", dir_->Path("v00_spread.tif")});
  ASSERT_EQ(r.code, 0) << r.err;
  const RasterF dsm = io::ReadFloatRaster(dir_->Path("v00_dsm.tif"));
  const Agreement a = Compare(dsm, truth, 0.1);
  EXPECT_GT(a.both, 2000);  // v00 sees a part of the grid
  EXPECT_LT(a.median_abs, 0.02) << a.median_abs;
  EXPECT_GT(a.within, 85) << a.within;
  const json j = io::ReadJsonFile(dir_->Path("v00_dsm.json"));
  EXPECT_EQ(j["statistic"], "median");
  EXPECT_EQ(j["maps"][0]["camera"], "pinhole");
  EXPECT_TRUE(fs::exists(dir_->Path("v00_spread.tif")));
}

TEST_F(DsmCommand, EvalDsmRecoversAKnownShiftAndMatchesPlainEval) {
  const MapGrid g = Grid(0.5);
  RasterF truth = sim::TrueDsm(*options_, g);
  truth.SetGeo(g.Geo());
  io::WriteFloatGeoTiff(dir_->Path("truth.tif"), truth);
  // D(x, y) = R(x - sx, y - sy) + sz: the exact DSM on the grid moved by -s, stored on g.
  const double sx = 0.8, sy = -0.55, sz = 0.3;
  MapGrid moved = g;
  moved.x0 -= sx;
  moved.y0 -= sy;
  RasterF shifted = sim::TrueDsm(*options_, moved);
  for (float& v : shifted.Vector()) v += static_cast<float>(sz);
  shifted.SetGeo(g.Geo());
  io::WriteFloatGeoTiff(dir_->Path("shifted.tif"), shifted);
  const auto r = RunCli({"eval", "--dsm", "--pred", dir_->Path("shifted.tif"), "--gt", dir_->Path("truth.tif"),
                         "--json", dir_->Path("nk.json"), "--diff", dir_->Path("diff.tif")});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = io::ReadJsonFile(dir_->Path("nk.json"));
  const json& c = j["dsm"]["coregistration"];
  EXPECT_NEAR(c["dx_m"].get<double>(), sx, 0.05) << r.out;  // a tenth of a 0.5 m cell
  EXPECT_NEAR(c["dy_m"].get<double>(), sy, 0.05) << r.out;
  EXPECT_NEAR(c["dz_m"].get<double>(), sz, 0.05) << r.out;
  EXPECT_NEAR(c["dx_px"].get<double>(), sx / 0.5, 0.1);
  EXPECT_TRUE(c["converged"].get<bool>());
  EXPECT_LT(3 * j["metrics"]["mae"].get<double>(), j["dsm"]["before_coregistration"]["mae"].get<double>());
  EXPECT_EQ(j["gsd"], 0.5);  // D_x in cells of the reference by default
  EXPECT_TRUE(j["by_mask"].contains("slope [0%;5%["));
  EXPECT_TRUE(fs::exists(dir_->Path("diff.tif")));

  // Same grid, no co-registration: exactly plain eval's metrics.
  ASSERT_EQ(RunCli({"eval", "--dsm", "--no-coregister", "--pred", dir_->Path("shifted.tif"), "--gt",
                    dir_->Path("truth.tif"), "--json", dir_->Path("raw.json"), "--gsd", "0.5"})
                .code,
            0);
  ASSERT_EQ(RunCli({"eval", "--pred", dir_->Path("shifted.tif"), "--gt", dir_->Path("truth.tif"), "--gsd", "0.5",
                    "--json", dir_->Path("plain.json")})
                .code,
            0);
  const json raw = io::ReadJsonFile(dir_->Path("raw.json")), plain = io::ReadJsonFile(dir_->Path("plain.json"));
  for (const char* k : {"mae", "sigma", "nmad", "median", "d_1", "d_3", "completeness", "n_evaluated"})
    EXPECT_EQ(raw["metrics"][k], plain["metrics"][k]) << k;
}

TEST_F(DsmCommand, BadInputExitsTwoWithOneLine) {
  const MapGrid g = Grid(1);
  RasterF t(g.width, g.height, 100.f);
  t.SetGeo(g.Geo());
  io::WriteFloatGeoTiff(dir_->Path("flat.tif"), t);
  RasterF far = t;
  GeoReference fg = g.Geo();
  fg.transform[0] += 1e5;
  far.SetGeo(fg);
  io::WriteFloatGeoTiff(dir_->Path("far.tif"), far);
  io::WriteFloatGeoTiff(dir_->Path("nogeo.tif"), RasterF(10, 10, 1.f));
  auto expect_fail = [&](std::vector<std::string> args, std::vector<std::string> needles) {
    const auto r = RunCli(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "'" << r.err << "' lacks " << n;
  };
  const std::string o = dir_->Path("bad.json");
  expect_fail({"eval", "--dsm", "--pred", dir_->Path("far.tif"), "--gt", dir_->Path("flat.tif"), "--json", o},
              {"do not overlap"});
  expect_fail({"eval", "--dsm", "--pred", dir_->Path("nogeo.tif"), "--gt", dir_->Path("flat.tif"), "--json", o},
              {"nogeo.tif", "no georeferencing"});
  expect_fail({"eval", "--dsm", "--pred", dir_->Path("flat.tif"), "--gt", dir_->Path("flat.tif"), "--json", o},
              {"Nuth & Kaab needs at least 500 cells", "found 0"});
  expect_fail({"eval", "--dsm", "--pred", dir_->Path("flat.tif"), "--gt", dir_->Path("flat.tif"), "--pred-heights",
               "ellipsoid", "--gt-heights", "geoid", "--json", o},
              {"--geoid"});
  expect_fail({"dsm", "--lidar", dir_->Path("scene/lidar"), "--out", dir_->Path("x.tif"), "--resolution", "1",
               "--crs", "EPSG:999999"},
              {"--crs", "EPSG:999999"});
  expect_fail({"dsm", "--lidar", dir_->Path("scene/lidar"), "--out", dir_->Path("x.tif"), "--resolution", "1",
               "--bounds", "0,0,10,10"},
              {"no Lidar tile meets the grid"});
  expect_fail({"dsm", "--lidar", dir_->Path("scene/lidar"), "--out", dir_->Path("x.tif")}, {"--resolution"});
  expect_fail({"dsm", dir_->Path("flat.tif"), "--out", dir_->Path("x.tif"), "--resolution", "1"},
              {"flat.tif", "--scene"});
  // Ellipsoidal to EGM2008 heights needs a geoid grid this machine lacks: PROJ offers only a
  // ballpark step (no vertical change), which dimkit refuses.
  expect_fail({"dsm", "--lidar", dir_->Path("scene/lidar"), "--out", dir_->Path("x.tif"), "--resolution", "1",
               "--crs", "EPSG:4326+3855", "--lidar-crs", "EPSG:4979"},
              {"ballpark"});
  EXPECT_FALSE(fs::exists(dir_->Path("x.tif")));
  EXPECT_FALSE(fs::exists(o));
}

// ---- real data -------------------------------------------------------------------------------

// SRTM of Ventoux (../shared/data/real/pleiades/dtm) warped onto a 90 m UTM grid, against itself
// moved by a known shift: Nuth & Kaab on real relief.
TEST(DsmReal, SrtmVentouxAgainstItselfShifted) {
  const std::string srtm = testing::SharedPath("data/real/pleiades/dtm/srtm_ventoux/srtm90_non_void_filled/N44E005.hgt");
  DIMKIT_SKIP_WITHOUT(srtm, "data/real/pleiades/dtm/srtm_ventoux");
  testing::ScratchDir dir;
  // 27 x 27 km around the summit (44.174 N, 5.279 E; UTM 31N ~ 682.3 km E, 4893.5 km N).
  MapGrid g = MapGrid::FromBounds(669000, 4880000, 696000, 4907000, 90, io::CrsWkt("EPSG:32631", "test"));
  RasterF ref = io::WarpToGrid(srtm, g);
  io::WriteFloatGeoTiff(dir.Path("ref.tif"), ref);
  const double sx = -37, sy = 21, sz = -4;  // 0.41 and 0.23 cells
  MapGrid moved = g;
  moved.x0 -= sx;
  moved.y0 -= sy;
  RasterF pred = io::WarpToGrid(srtm, moved);
  for (float& v : pred.Vector()) v += static_cast<float>(sz);
  pred.SetGeo(g.Geo());
  io::WriteFloatGeoTiff(dir.Path("pred.tif"), pred);
  const auto r = RunCli({"eval", "--dsm", "--pred", dir.Path("pred.tif"), "--gt", dir.Path("ref.tif"), "--json",
                         dir.Path("o.json"), "--threshold", "50"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json c = io::ReadJsonFile(dir.Path("o.json"))["dsm"]["coregistration"];
  EXPECT_NEAR(c["dx_m"].get<double>(), sx, 9) << r.out;
  EXPECT_NEAR(c["dy_m"].get<double>(), sy, 9) << r.out;
  EXPECT_NEAR(c["dz_m"].get<double>(), sz, 1) << r.out;

  // The raw tile in geographic coordinates against the UTM grid: GDAL reprojects; no shift.
  const auto q = RunCli({"eval", "--dsm", "--pred", srtm, "--gt", dir.Path("ref.tif"), "--json", dir.Path("geo.json"),
                         "--threshold", "50"});
  ASSERT_EQ(q.code, 0) << q.err;
  const json k = io::ReadJsonFile(dir.Path("geo.json"));
  EXPECT_LT(std::hypot(k["dsm"]["coregistration"]["dx_m"].get<double>(),
                       k["dsm"]["coregistration"]["dy_m"].get<double>()),
            9)
      << q.out;
  EXPECT_NE(k["dsm"]["resampling"].get<std::string>().find("GDAL warp"), std::string::npos);
  EXPECT_EQ(k["dsm"]["pred_crs"], "EPSG:4326");
  // Two DSMs in degrees: refused, with what to do.
  const auto b = RunCli({"eval", "--dsm", "--pred", srtm, "--gt", srtm, "--json", dir.Path("deg.json")});
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.err.find("both on grids in degrees"), std::string::npos) << b.err;
  EXPECT_FALSE(fs::exists(dir.Path("deg.json")));
}

// A real airborne Lidar (../shared/data/lidar/autzen_trim.las, 110 000 points, feet): the
// highest return of every class against the ground class only, on one grid.
TEST(DsmReal, AutzenLidarAllReturnsAboveTheGround) {
  const std::string las = testing::SharedPath("data/lidar/autzen_trim.las");
  DIMKIT_SKIP_WITHOUT(las, "data/lidar/autzen_trim.las");
  testing::ScratchDir dir;
  const auto a = RunCli({"dsm", "--lidar", las, "--out", dir.Path("all.tif"), "--resolution", "3", "--fill", "3"});
  ASSERT_EQ(a.code, 0) << a.err;
  const auto g = RunCli({"dsm", "--lidar", las, "--out", dir.Path("ground.tif"), "--like", dir.Path("all.tif"),
                         "--class", "2", "--statistic", "max"});
  ASSERT_EQ(g.code, 0) << g.err;
  const RasterF all = io::ReadFloatRaster(dir.Path("all.tif")), ground = io::ReadFloatRaster(dir.Path("ground.tif"));
  ASSERT_EQ(all.Width(), ground.Width());
  int64_t both = 0, above = 0, valid = 0;
  for (size_t i = 0; i < all.Size(); ++i) {
    valid += IsValid(all.Data()[i]);
    if (!IsValid(all.Data()[i]) || !IsValid(ground.Data()[i])) continue;
    ++both;
    above += all.Data()[i] >= ground.Data()[i] - 1e-3;
  }
  EXPECT_GT(valid, all.Size() / 2);
  EXPECT_GT(both, 1000);
  // Filled cells of `all` may interpolate below a ground return; every other cell is above.
  EXPECT_GT(above, both * 0.99);
  const json j = io::ReadJsonFile(dir.Path("ground.json"));
  EXPECT_LT(j["lidar"]["points_kept"].get<int64_t>(), j["lidar"]["points_read"].get<int64_t>());
}

// The real Pleiades pair of Ventoux (../shared/data/real/pleiades/crops_with_rpc): coregister
// --tie-points, match a, its height map (ellipsoidal) to a 2 m UTM DSM, then against SRTM (above
// EGM96) on the DSM's grid. SRTM is 90 m with ~10 m errors, so this checks the chain and the
// datum, coarsely: with EGM96 (N ~ 49 m here) the heights agree; taken as the same datum they are
// N apart. The crop is 270 m wide, three SRTM cells: too small for Nuth & Kaab against SRTM,
// so both comparisons run without it (--no-coregister) and read the median difference.
TEST(DsmReal, PleiadesVentouxAgainstSrtmAndEgm96) {
  const std::string crops = testing::SharedPath("data/real/pleiades/crops_with_rpc");
  const std::string srtm = testing::SharedPath("data/real/pleiades/dtm/srtm_ventoux/srtm90_non_void_filled/N44E005.hgt");
  const std::string geoid = testing::SharedPath("data/real/pleiades/dtm/geoid/egm96_15.gtx");
  DIMKIT_SKIP_WITHOUT(crops, "data/real/pleiades/crops_with_rpc");
  DIMKIT_SKIP_WITHOUT(srtm, "data/real/pleiades/dtm/srtm_ventoux");
  DIMKIT_SKIP_WITHOUT(geoid, "data/real/pleiades/dtm/geoid");
  testing::ScratchDir dir;
  io::WriteTextFile(dir.Path("cams/a.json"), R"({"model": "rpc", "width": 500, "height": 500, "rpc": ")" + crops +
                                                 R"(/ventoux_left_rpc.tif"})");
  io::WriteTextFile(dir.Path("cams/b.json"), R"({"model": "rpc", "width": 498, "height": 495, "rpc": ")" + crops +
                                                 R"(/ventoux_right_rpc.tif"})");
  io::WriteTextFile(dir.Path("scene.json"), R"({"name": "ventoux", "crs": "EPSG:32631", "images": [{"id": "a", "image": ")" +
                                                crops + R"(/ventoux_left_rpc.tif", "camera": "cams/a.json"}, {"id": "b", "image": ")" +
                                                crops + R"(/ventoux_right_rpc.tif", "camera": "cams/b.json"}]})");
  ASSERT_EQ(RunCli({"coregister", dir.Path("scene.json"), "--tie-points", "--quiet", "--out", dir.Path("c/scene.json")}).code, 0);
  ASSERT_EQ(RunCli({"match", dir.Path("c/scene.json"), "--ref", "a", "--quiet", "--out", dir.Path("a.tif")}).code, 0);
  const auto d = RunCli({"dsm", dir.Path("a.tif"), "--out", dir.Path("dsm.tif"), "--resolution", "2", "--fill", "5"});
  ASSERT_EQ(d.code, 0) << d.err;
  const json dj = io::ReadJsonFile(dir.Path("dsm.json"));
  EXPECT_NE(dj["heights"].get<std::string>().find("ellipsoidal"), std::string::npos);
  EXPECT_EQ(dj["grid"]["crs"], "EPSG:32631");
  const auto e = RunCli({"eval", "--dsm", "--no-coregister", "--pred", dir.Path("dsm.tif"), "--gt", srtm,
                         "--pred-heights", "ellipsoid",
                         "--gt-heights", "geoid", "--geoid", geoid, "--threshold", "50", "--json", dir.Path("e.json")});
  ASSERT_EQ(e.code, 0) << e.err;
  const json j = io::ReadJsonFile(dir.Path("e.json"));
  EXPECT_EQ(j["dsm"]["grid"]["of"], "the prediction (--pred)");  // SRTM is in degrees
  EXPECT_NE(j["dsm"]["heights"]["converted"].get<std::string>().find("egm96"), std::string::npos);
  const double dz = j["metrics"]["median"].get<double>();
  EXPECT_LT(std::abs(dz), 12) << e.out;
  EXPECT_LT(j["metrics"]["nmad"].get<double>(), 15) << e.out;
  EXPECT_GT(j["metrics"]["completeness"].get<double>(), 50) << e.out;
  // The same heights taken as one datum: the geoid's undulation stays in dz.
  const auto f = RunCli({"eval", "--dsm", "--no-coregister", "--pred", dir.Path("dsm.tif"), "--gt", srtm,
                         "--threshold", "100", "--json", dir.Path("f.json")});
  ASSERT_EQ(f.code, 0) << f.err;
  const double dz_raw = io::ReadJsonFile(dir.Path("f.json"))["metrics"]["median"].get<double>();
  EXPECT_NEAR(dz_raw - dz, 49.3, 2) << f.out;  // EGM96 at Ventoux
}

}  // namespace
}  // namespace dimkit
