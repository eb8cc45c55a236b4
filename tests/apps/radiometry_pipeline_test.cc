// One synthetic scene rendered at 8 bits and at 12 bits in UInt16 (as satellite products store
// it): with the radiometry from the data, match gives the same depths from either.
#include <cmath>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
using testing::RunCli;

std::string Synth(const testing::ScratchDir& dir, const std::string& name, const std::string& render) {
  std::ofstream(dir.Path(name + ".json")) << R"({
    "name": "radiometry", "city": { "width_m": 90, "depth_m": 80, "buildings": 6, "trees": 6, "cars": 5,
                                    "block_min_m": 14, "block_max_m": 22 },
    "cameras": { "width": 192, "height": 144, "gsd_m": 0.16, "flying_height_m": 100, "views": 3, "strips": 1 },
    "render": )" + render + R"(, "lidar": { "density": 6 }, "gcp": { "count": 12 } })";
  const std::string out = dir.Path(name);
  const auto r = RunCli({"synth", "--out", out, "--config", dir.Path(name + ".json")});
  EXPECT_EQ(r.code, 0) << r.err;
  return out;
}

// Share of the pixels valid in both maps whose depths agree within `tol` metres.
double Agreement(const RasterF& a, const RasterF& b, double tol, size_t* both) {
  size_t n = 0, close = 0;
  for (size_t i = 0; i < a.Size(); ++i)
    if (IsValid(a.Data()[i]) && IsValid(b.Data()[i])) {
      ++n;
      close += std::abs(a.Data()[i] - b.Data()[i]) < tol;
    }
  *both = n;
  return n ? double(close) / n : 0;
}

TEST(RadiometryPipeline, TwelveBitRenderingMatchesLikeEightBit) {
  testing::ScratchDir dir;
  const std::string s8 = Synth(dir, "b8", R"({ "supersampling": 1 })");
  // A real product's range (a few hundred to a few thousand DN), without and with NBITS.
  const std::string s12 = Synth(dir, "b12", R"({ "supersampling": 1, "bits": 12, "dark_dn": 300, "bright_dn": 2800 })");
  const std::string s12n =
      Synth(dir, "b12n", R"({ "supersampling": 1, "bits": 12, "dark_dn": 300, "bright_dn": 2800, "nbits_tag": true })");
  EXPECT_EQ(io::ReadRasterInfo(s12 + "/images/v01.tif").type, "UInt16");
  std::map<std::string, RasterF> depth;
  for (const auto& [name, scene] : {std::pair{"b8", s8}, std::pair{"b12", s12}, std::pair{"b12n", s12n}}) {
    const std::string out = dir.Path(std::string(name) + "_v01.tif");
    const auto r = RunCli({"match", scene + "/truth/scene.json", "--ref", "v01", "--out", out});
    ASSERT_EQ(r.code, 0) << r.err;
    depth[name] = io::ReadFloatRaster(out);
    const auto side = io::ReadJsonFile(dir.Path(std::string(name) + "_v01.json"));
    const std::string source = side["radiometry"]["images"]["v01"]["source"];
    EXPECT_EQ(source, name == std::string("b8") ? "8-bit" : name == std::string("b12") ? "percentiles 0.1/99.9" : "NBITS=12");
  }
  // The three renderings differ by their quantisation (12 bits is finer) and, for the two
  // 12-bit ones, by the grey range the thresholds see; 1 GSD (0.16 m) is the tolerance.
  for (const char* name : {"b12", "b12n"}) {
    SCOPED_TRACE(name);
    size_t both = 0;
    const double agree = Agreement(depth["b8"], depth[name], 0.16, &both);
    EXPECT_GT(both, depth["b8"].Size() * 8 / 10);
    EXPECT_GT(agree, 0.97) << both << " pixels valid in both";
    std::cout << name << " vs 8-bit: " << 100 * agree << " % of " << both << " pixels within 1 GSD\n";
  }
  // The old rule by type squeezes 300..2800 into grey 1..11: matching falls apart.
  const std::string old = dir.Path("type_v01.tif");
  ASSERT_EQ(RunCli({"match", s12 + "/truth/scene.json", "--ref", "v01", "--out", old, "--radiometry", "type"}).code, 0);
  size_t both = 0;
  const double agree = Agreement(depth["b8"], io::ReadFloatRaster(old), 0.16, &both);
  EXPECT_LT(agree * both, 0.9 * depth["b8"].Size());
  std::cout << "type rule vs 8-bit: " << 100 * agree << " % of " << both << " pixels within 1 GSD\n";
}

TEST(RadiometryPipeline, BadRenderOptionsAreRefused) {
  testing::ScratchDir dir;
  std::ofstream(dir.Path("c.json")) << R"({ "render": { "bits": 10 } })";
  auto r = RunCli({"synth", "--out", dir.Path("o"), "--config", dir.Path("c.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("render.bits"), std::string::npos) << r.err;
  std::ofstream(dir.Path("d.json")) << R"({ "render": { "bits": 12, "dark_dn": 900, "bright_dn": 100 } })";
  r = RunCli({"synth", "--out", dir.Path("o"), "--config", dir.Path("d.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("dark_dn"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace dimkit
