// dimkit export-pairs on the tiny synthetic scene: the tile layout of formats.md, index.csv
// against the tiles written, KITTI's uint16 disparities, GT made from the Lidar when no --gt
// is given, and bad input.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;

class ExportPairsCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::ScratchDir;
    const auto r = testing::RunCli({"synth", "--out", dir_->Path("scene"), "--config",
                                    std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"});
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Scene() { return dir_->Path("scene/truth/scene.json"); }
  static std::string Truth() { return dir_->Path("scene/truth/depth"); }
  static testing::ScratchDir* dir_;
};
testing::ScratchDir* ExportPairsCommand::dir_ = nullptr;

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(f, line);) {
    std::vector<std::string> row;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

TEST_F(ExportPairsCommand, WritesTilesIndexAndKittiDisparities) {
  const std::string out = dir_->Path("pairs");
  const auto r = testing::RunCli({"export-pairs", Scene(), "--gt", Truth(), "--out", out, "--tile", "128",
                                  "--tile-overlap", "32", "--layout", "kitti", "--max-pairs", "3"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 pairs"), std::string::npos) << r.out;
  const auto rows = ReadCsv(out + "/index.csv");
  ASSERT_GT(rows.size(), 4u);
  EXPECT_EQ(rows[0][0], "pair");
  EXPECT_EQ(rows[0].size(), 12u);
  int tile_dirs = 0;
  for (const auto& pair : fs::directory_iterator(out))
    if (pair.is_directory())
      for ([[maybe_unused]] const auto& t : fs::directory_iterator(pair.path())) ++tile_dirs;
  EXPECT_EQ(size_t(tile_dirs), rows.size() - 1) << "every tile written is indexed, and only those";
  for (size_t i = 1; i < rows.size(); ++i) {
    const std::string t = out + "/" + rows[i][0] + "/" + rows[i][1];
    for (const char* f : {"left.tif", "right.tif", "disparity.tif", "occlusion.tif", "pair.json", "disparity.png"})
      ASSERT_TRUE(fs::exists(t + "/" + f)) << t << "/" << f;
    const RasterF d = io::ReadFloatRaster(t + "/disparity.tif");
    const RasterF k = io::ReadFloatRaster(t + "/disparity.png");
    EXPECT_EQ(d.Width(), std::stoi(rows[i][6]));
    EXPECT_EQ(d.Height(), std::stoi(rows[i][7]));
    float lo = 1e9, hi = -1e9;
    int64_t known = 0;
    for (size_t p = 0; p < d.Size(); ++p) {
      const float v = d.Data()[p];
      if (!std::isfinite(v)) {
        EXPECT_EQ(k.Data()[p], 0.f);
        continue;
      }
      ++known;
      lo = std::min(lo, v), hi = std::max(hi, v);
      EXPECT_NEAR(k.Data()[p] / 256.0, v, 0.5 / 256 + 1e-6);
    }
    EXPECT_NEAR(lo, std::stod(rows[i][8]), 1e-3);
    EXPECT_NEAR(hi, std::stod(rows[i][9]), 1e-3);
    EXPECT_NEAR(double(known) / d.Size(), std::stod(rows[i][10]), 1e-4);
    const auto meta = io::ReadJsonFile(t + "/pair.json");
    EXPECT_EQ(meta["left"], rows[i][2]);
    EXPECT_GT(meta["focal"].get<double>(), 0);
    EXPECT_GT(meta["baseline"].get<double>(), 0);
    EXPECT_EQ(meta["homography_left"].size(), 9u);
    EXPECT_EQ(meta["tile"]["x"], std::stoi(rows[i][4]));
  }
  const auto summary = io::ReadJsonFile(out + "/export.json");
  EXPECT_EQ(summary["pairs"].size(), 3u);
  EXPECT_EQ(summary["candidates"].size(), 10u);  // 5 images: every pair described
}

TEST_F(ExportPairsCommand, MakesGtFromTheLidarWithoutGtFolder) {
  const std::string out = dir_->Path("pairs_lidar");
  const auto r = testing::RunCli({"export-pairs", Scene(), "--out", out, "--images", "v00,v01", "--tile", "256"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = ReadCsv(out + "/index.csv");
  ASSERT_EQ(rows.size(), 2u);  // one pair, one tile (192 x 144 < 256)
  // Lidar GT covers less than the exact truth, but most of the scene.
  EXPECT_GT(std::stod(rows[1][10]), 0.5);
  EXPECT_NE(io::ReadJsonFile(out + "/export.json")["gt"].get<std::string>().find("Lidar"), std::string::npos);
}

TEST_F(ExportPairsCommand, BadInputExitsTwoNamingTheProblem) {
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"export-pairs", Scene(), "--out", dir_->Path("bad")};
    args.insert(args.end(), extra.begin(), extra.end());
    return testing::RunCli(args);
  };
  auto r = run({"--gt", dir_->Path("nowhere")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no GT depth for image 'v00'"), std::string::npos) << r.err;
  r = run({"--gt", Truth(), "--min-overlap", "1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no pair qualifies"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("overlap"), std::string::npos) << r.err;
  r = run({"--gt", Truth(), "--bh", "0.5"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--bh"), std::string::npos) << r.err;
  r = run({"--gt", Truth(), "--resample", "cubic"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--resample"), std::string::npos) << r.err;
  r = run({"--gt", Truth(), "--images", "v00"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("two images"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_->Path("bad") + "/index.csv"));
}

}  // namespace
}  // namespace dimkit
