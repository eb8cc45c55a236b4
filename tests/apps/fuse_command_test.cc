// dimkit fuse on the default sample: late fusion beats nothing in particular, but it must give
// real depths (a floor measured on this scene), write its pairwise maps and sidecar, and refuse
// bad input.
#include <filesystem>

#include <gtest/gtest.h>

#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;

const std::string kScene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/scene.json";
const std::string kTruth = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/truth/depth/v02.tif";

TEST(FuseCommand, FusesPairwiseDepthsOfTheReference) {
  testing::ScratchDir dir;
  const std::string out = dir.Path("late.tif");
  auto r = testing::RunCli({"fuse", kScene, "--ref", "v02", "--views", "v01,v03,v00,v04", "--out", out,
                            "--pairs-dir", dir.Path("pairs")});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* q : {"v01", "v03", "v00", "v04"}) EXPECT_TRUE(fs::exists(dir.Path(std::string("pairs/v02-") + q + ".tif")));
  const auto side = io::ReadJsonFile(dir.Path("late.json"));
  EXPECT_EQ(side["pairs"].size(), 4u);
  EXPECT_GT(side["fusion"]["fused"].get<int64_t>(), 0);
  r = testing::RunCli({"eval", "--pred", out, "--gt", kTruth, "--gsd", "0.08", "--json", dir.Path("e.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto m = io::ReadJsonFile(dir.Path("e.json"))["metrics"];
  // Measured: D_3xGSD 51.3 %, completeness 62.8 % (early fusion, dimkit match: 69.8 / 87.8).
  EXPECT_GT(m["d_3"].get<double>(), 47);
  EXPECT_GT(m["completeness"].get<double>(), 58);
}

TEST(FuseCommand, BadInputExitsTwo) {
  testing::ScratchDir dir;
  auto r = testing::RunCli({"fuse", kScene, "--ref", "v02", "--out", dir.Path("x.png")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(".tif or .pfm"), std::string::npos) << r.err;
  r = testing::RunCli({"fuse", kScene, "--ref", "v02", "--tolerance", "2", "--out", dir.Path("x.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--tolerance"), std::string::npos) << r.err;
  r = testing::RunCli({"fuse", kScene, "--ref", "nope", "--out", dir.Path("x.tif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--ref"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.Path("x.tif")));
}

}  // namespace
}  // namespace dimkit
