// Real Pleiades pairs (../shared/data/real/pleiades, CNES shareloc / CARS test data) end to end:
// matching with defaults only (radiometry and height range from the data), and the relative
// orientation of RPC images on tie points, including the deliberately biased right camera.
#include <algorithm>
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "io/dem_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
using testing::RunCli;

// A two-image scene of the crops (`image_dir`/<file>) with RPCs from `rpc_a`, `rpc_b`.
std::string PairScene(const testing::ScratchDir& dir, const std::string& name, const std::string& crs,
                      const std::string& img_a, const std::string& rpc_a, int wa, int ha, const std::string& img_b,
                      const std::string& rpc_b, int wb, int hb) {
  io::WriteTextFile(dir.Path(name + "/cams/a.json"),
                    StrCat(R"({"model": "rpc", "width": )", wa, R"(, "height": )", ha, R"(, "rpc": ")", rpc_a, "\"}"));
  io::WriteTextFile(dir.Path(name + "/cams/b.json"),
                    StrCat(R"({"model": "rpc", "width": )", wb, R"(, "height": )", hb, R"(, "rpc": ")", rpc_b, "\"}"));
  const std::string scene = dir.Path(name + "/scene.json");
  io::WriteTextFile(scene, StrCat(R"({"name": ")", name, R"(", "crs": ")", crs, R"(", "images": [)",
                                  R"({"id": "a", "image": ")", img_a, R"(", "camera": "cams/a.json"}, )",
                                  R"({"id": "b", "image": ")", img_b, R"(", "camera": "cams/b.json"}]})"));
  return scene;
}

TEST(SatelliteReal, PairsMatchWithDefaults) {
  const std::string root = testing::SharedPath("data/real/pleiades");
  DIMKIT_SKIP_WITHOUT(root, "data/real/pleiades");
  testing::ScratchDir dir;
  const std::string c = root + "/crops_with_rpc/";
  struct Case { std::string name, crs, a, b; int wa, ha, wb, hb; };
  for (const Case& k : {Case{"ventoux", "EPSG:32631", c + "ventoux_left_rpc.tif", c + "ventoux_right_rpc.tif", 500, 500, 498, 495},
                        Case{"gizeh", "EPSG:32636", c + "gizeh_img1_rpc.tif", c + "gizeh_img2_rpc.tif", 800, 801, 795, 801}}) {
    SCOPED_TRACE(k.name);
    const std::string scene = PairScene(dir, k.name, k.crs, k.a, k.a, k.wa, k.ha, k.b, k.b, k.wb, k.hb);
    const std::string out = dir.Path(k.name + "/a.tif");
    const auto r = RunCli({"match", scene, "--ref", "a", "--out", out});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = io::ReadJsonFile(dir.Path(k.name + "/a.json"));
    EXPECT_EQ(j["range"]["source"].get<std::string>().rfind("sift", 0), 0u) << j["range"];
    EXPECT_EQ(j["radiometry"]["images"]["a"]["source"], "percentiles 0.1/99.9");
    // 12-bit values (UInt16 or Float32): the range is that of the data, not of the type.
    EXPECT_LT(j["radiometry"]["images"]["a"]["max"].get<double>(), 4096);
    EXPECT_GT(j["valid_pixels"].get<double>(), 0.5 * double(k.wa) * k.ha);
  }
}

TEST(SatelliteReal, TiePointsRecoverTheBiasedCamera) {
  const std::string root = testing::SharedPath("data/real/pleiades");
  DIMKIT_SKIP_WITHOUT(root, "data/real/pleiades");
  testing::ScratchDir dir;
  const std::string img = root + "/image/phr_ventoux/", rpc = root + "/rpc/phr_ventoux/";
  std::array<double, 2> shift[2];
  for (int biased = 0; biased < 2; ++biased) {
    const std::string name = biased ? "biased" : "plain";
    const std::string scene = PairScene(dir, name, "EPSG:32631", img + "left_image.tif", rpc + "left_image.geom", 500, 500,
                                        img + "right_image.tif",
                                        rpc + (biased ? "right_image_bias.geom" : "right_image.geom"), 498, 495);
    const auto r = RunCli({"coregister", scene, "--tie-points", "--out", dir.Path(name + "/c/scene.json"), "--report",
                           dir.Path(name + "/c")});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto rep = io::ReadJsonFile(dir.Path(name + "/c/coregister.json"));
    ASSERT_EQ(rep["rpc_pairs"].size(), 1u);
    const auto& pair = rep["rpc_pairs"][0];
    EXPECT_GT(pair["tie_points"].get<int>(), 200);
    EXPECT_GT(pair["vertical_parallax_rms_px"]["before"].get<double>(), biased ? 15.0 : 2.0);
    EXPECT_LT(pair["vertical_parallax_rms_px"]["after"].get<double>(), 0.5);
    const auto& c = rep["rpc_corrections"]["b"];
    shift[biased] = {c[0].get<double>(), c[3].get<double>()};
    EXPECT_EQ(rep["rpc_corrections"]["a"][0].get<double>(), 0.0);  // the gauge
  }
  // The biased .geom moves the right image by 60 lines. Without GCPs only the part across the
  // epipolar lines is observable (the rest is a height offset): the recovered difference must
  // be the orthogonal projection of (0, -60) onto some direction, and a large one.
  const double dx = shift[1][0] - shift[0][0], dy = shift[1][1] - shift[0][1];
  const double rx = 0 - dx, ry = -60 - dy;  // the unobserved remainder
  EXPECT_GT(std::hypot(dx, dy), 10);
  EXPECT_LT(std::abs(dx * rx + dy * ry) / (std::hypot(dx, dy) * std::hypot(rx, ry)), 0.05);
}

TEST(SatelliteReal, AffineBiasOnTiePoints) {
  const std::string root = testing::SharedPath("data/real/pleiades");
  DIMKIT_SKIP_WITHOUT(root, "data/real/pleiades");
  testing::ScratchDir dir;
  const std::string c = root + "/crops_with_rpc/";
  const std::string scene = PairScene(dir, "gizeh", "EPSG:32636", c + "gizeh_img1_rpc.tif", c + "gizeh_img1_rpc.tif", 800,
                                      801, c + "gizeh_img2_rpc.tif", c + "gizeh_img2_rpc.tif", 795, 801);
  const auto r = RunCli({"coregister", scene, "--tie-points", "--rpc-affine", "--fixed", "b", "--out",
                         dir.Path("c/scene.json"), "--report", dir.Path("c")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rep = io::ReadJsonFile(dir.Path("c/coregister.json"));
  EXPECT_LT(rep["rpc_pairs"][0]["vertical_parallax_rms_px"]["after"].get<double>(), 0.35);
  // --fixed b holds b; a moves, by about the opposite of what b moves by when a is held (0.51 px).
  for (int k = 0; k < 6; ++k) EXPECT_EQ(rep["rpc_corrections"]["b"][k].get<double>(), 0.0);
  EXPECT_NEAR(rep["rpc_corrections"]["a"][0].get<double>(), -0.5, 0.3);
  EXPECT_EQ(rep["radiometry"]["images"]["a"]["source"], "percentiles 0.1/99.9");
}

TEST(SatelliteReal, AnImageOverlappingNoOtherIsRefused) {
  const std::string root = testing::SharedPath("data/real/pleiades");
  DIMKIT_SKIP_WITHOUT(root, "data/real/pleiades");
  testing::ScratchDir dir;
  const std::string c = root + "/crops_with_rpc/";
  // Ventoux and Gizeh: 2500 km apart (a scene in UTM 31N holding an image over Egypt).
  const std::string scene = PairScene(dir, "far", "EPSG:4326", c + "ventoux_left_rpc.tif", c + "ventoux_left_rpc.tif",
                                      500, 500, c + "gizeh_img1_rpc.tif", c + "gizeh_img1_rpc.tif", 800, 801);
  const auto r = RunCli({"coregister", scene, "--tie-points", "--out", dir.Path("far/c/scene.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("overlaps no other image"), std::string::npos) << r.err;
}

// SRTM + EGM96 as the DEM: the height range of a match, the along-epipolar part of the biased
// camera's error that tie points alone cannot see, and a coarse check of the heights.
TEST(SatelliteReal, DemGivesRangeAndAbsoluteHeights) {
  const std::string root = testing::SharedPath("data/real/pleiades");
  DIMKIT_SKIP_WITHOUT(root, "data/real/pleiades");
  testing::ScratchDir dir;
  const std::string dem = root + "/dtm/srtm_ventoux/srtm90_non_void_filled/N44E005.hgt";
  const std::string geoid = root + "/dtm/geoid/egm96_15.gtx";
  const std::string img = root + "/image/phr_ventoux/", rpc = root + "/rpc/phr_ventoux/";
  std::array<double, 2> shift[2];
  std::string corrected;
  for (int biased = 0; biased < 2; ++biased) {
    const std::string name = biased ? "biased" : "plain";
    const std::string scene = PairScene(dir, name, "EPSG:32631", img + "left_image.tif", rpc + "left_image.geom", 500, 500,
                                        img + "right_image.tif",
                                        rpc + (biased ? "right_image_bias.geom" : "right_image.geom"), 498, 495);
    const auto r = RunCli({"coregister", scene, "--tie-points", "--dem", dem, "--dem-geoid", geoid, "--out",
                           dir.Path(name + "/c/scene.json"), "--report", dir.Path(name + "/c")});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto c = io::ReadJsonFile(dir.Path(name + "/c/coregister.json"))["rpc_corrections"]["b"];
    shift[biased] = {c[0].get<double>(), c[3].get<double>()};
    if (biased) corrected = dir.Path(name + "/c/scene.json");
  }
  // With the DEM the whole 60-line error is seen, along the epipolar lines too.
  EXPECT_NEAR(shift[1][0] - shift[0][0], 0, 0.5);
  EXPECT_NEAR(shift[1][1] - shift[0][1], -60, 0.5);

  // Match the corrected biased pair with the DEM's range; compare its heights with SRTM + EGM96.
  const std::string out = dir.Path("left.tif");
  const auto m = RunCli({"match", corrected, "--ref", "a", "--dem", dem, "--dem-geoid", geoid, "--out", out});
  ASSERT_EQ(m.code, 0) << m.err;
  const auto side = io::ReadJsonFile(dir.Path("left.json"));
  EXPECT_NE(side["range"]["source"].get<std::string>().find("N44E005.hgt"), std::string::npos) << side["range"];
  const Scene s = io::ReadScene(corrected);
  const auto cam = io::ReadImageCamera(s.images[0], s.crs);
  const auto terrain = io::OpenDem(dem, geoid, s.crs);
  const RasterF h = io::ReadFloatRaster(out);
  std::vector<double> d;
  // The crops overlap on the reference's rows 330-499 (the README): compare there.
  for (int y = 340; y < h.Height(); y += 4)
    for (int x = 0; x < h.Width(); x += 4) {
      const float v = h.At(x, y);
      if (!IsValid(v)) continue;
      const Eigen::Vector3d X = cam->Unproject(x, y, v);
      if (const auto t = terrain->HeightAt(X.x(), X.y())) d.push_back(v - *t);
    }
  ASSERT_GT(d.size(), 1000u);
  std::sort(d.begin(), d.end());
  const double median = d[d.size() / 2];
  std::vector<double> dev;
  for (double x : d) dev.push_back(std::abs(x - median));
  std::sort(dev.begin(), dev.end());
  const double nmad = 1.4826 * dev[dev.size() / 2];
  std::cout << "Ventoux (biased right, corrected with tie points + SRTM) height - (SRTM + EGM96): median " << median
            << " m, NMAD " << nmad << " m over " << d.size() << " pixels\n";
  EXPECT_LT(std::abs(median), 10);  // SRTM is 90 m and +-10 m: a coarse check
  EXPECT_LT(nmad, 15);

  // A DEM that does not cover the image: Gizeh against the Ventoux tile.
  const std::string c = root + "/crops_with_rpc/";
  const std::string gizeh = PairScene(dir, "gizeh", "EPSG:32636", c + "gizeh_img1_rpc.tif", c + "gizeh_img1_rpc.tif", 800,
                                      801, c + "gizeh_img2_rpc.tif", c + "gizeh_img2_rpc.tif", 795, 801);
  const auto bad = RunCli({"match", gizeh, "--ref", "a", "--dem", dem, "--out", dir.Path("g.tif")});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("N44E005.hgt"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("does not cover"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace dimkit
