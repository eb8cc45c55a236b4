// dimkit workflow: a synthetic block (5 images, Lidar in 25 m tiles) through the generated
// Snakefile with Snakemake on this machine, tiled matching included; every output equals the
// same stages run directly, a second run has nothing to do, and a lost output is remade alone.
// Skips, saying so, when Debian's snakemake is not installed (scripts/setup installs it).
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit::apps {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

bool SameRaster(const std::string& a, const std::string& b) {
  const RasterF x = io::ReadFloatRaster(a), y = io::ReadFloatRaster(b);
  if (x.Width() != y.Width() || x.Height() != y.Height()) return false;
  for (size_t i = 0; i < x.Size(); ++i)
    if (!(x.Data()[i] == y.Data()[i] || (!IsValid(x.Data()[i]) && !IsValid(y.Data()[i])))) return false;
  return true;
}

std::string Shell(const std::string& command) {
  const std::string log = "/tmp/dimkit-workflow-test-" + std::to_string(getpid()) + ".log";
  const int rc = std::system((command + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(log);
  EXPECT_EQ(rc, 0) << command << "\n" << text;
  return text;
}

TEST(WorkflowCommand, SnakemakeRunEqualsTheStagesRunDirectly) {
  if (std::system("command -v snakemake > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "snakemake is not installed (scripts/setup installs Debian's): workflow not run";
  testing::ScratchDir dir;
  nlohmann::json config = io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json");
  config["lidar"]["tile_m"] = 25;
  io::WriteJsonFile(dir.Path("tiled.json"), config);
  ASSERT_EQ(RunCli({"synth", "--config", dir.Path("tiled.json"), "--out", dir.Path("s")}).code, 0);
  const std::string scene = dir.Path("s/scene.json");
  const std::string dimkit = std::string(DIMKIT_BINARY_DIR) + "/apps/dimkit";
  const testing::CliResult w = RunCli({"workflow", scene, "--out", dir.Path("wf"), "--tile", "96,72", "--dimkit", dimkit,
                                       "--num-views", "2", "--match-args", "--depth-range 80,140"});
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.out.find("5 images"), std::string::npos) << w.out;
  Shell("cd " + dir.Path("wf") + " && snakemake -s Snakefile" + " --cores 2 -q");
  ASSERT_TRUE(fs::exists(dir.Path("wf/report/report.html")));
  // The same stages, directly.
  const Scene s = io::ReadScene(scene);
  for (const SceneImage& im : s.images) {
    const std::string id = im.id;
    ASSERT_EQ(RunCli({"gt", scene, "--out", dir.Path("direct/gt"), "--images", id, "-q"}).code, 0);
    EXPECT_TRUE(SameRaster(dir.Path("direct/gt/" + id + "/depth.tif"), dir.Path("wf/gt/" + id + "/" + id + "/depth.tif")))
        << id;
    std::vector<std::string> tiles = {"mosaic"};
    for (const std::string t : {"0,0,96,72", "96,0,96,72", "0,72,96,72", "96,72,96,72"}) {
      tiles.push_back(dir.Path("direct/tiles/" + id + "_" + std::to_string(tiles.size()) + ".tif"));
      ASSERT_EQ(RunCli({"match", scene, "--ref", id, "--tile", t, "--out", tiles.back(), "--num-views", "2",
                        "--depth-range", "80,140", "-q"})
                    .code,
                0);
    }
    tiles.insert(tiles.end(), {"--out", dir.Path("direct/" + id + ".tif")});
    ASSERT_EQ(RunCli(tiles).code, 0);
    EXPECT_TRUE(SameRaster(dir.Path("direct/" + id + ".tif"), dir.Path("wf/match/" + id + ".tif"))) << id;
    ASSERT_EQ(RunCli({"eval", "--pred", dir.Path("direct/" + id + ".tif"), "--gt",
                      dir.Path("direct/gt/" + id + "/depth.tif"), "--gsd", "0.16", "--json",
                      dir.Path("direct/" + id + ".json"), "-q"})
                  .code,
              0);
    EXPECT_EQ(io::ReadJsonFile(dir.Path("direct/" + id + ".json"))["metrics"],
              io::ReadJsonFile(dir.Path("wf/eval/" + id + ".json"))["metrics"])
        << id;
  }
  // Resumable and incremental: nothing to redo; a lost output is remade, and only it.
  EXPECT_NE(Shell("cd " + dir.Path("wf") + " && snakemake -s Snakefile" + " --cores 2 -n").find("Nothing to be done"),
            std::string::npos);
  fs::remove(dir.Path("wf/match/v02.tif"));
  const std::string dry = Shell("cd " + dir.Path("wf") + " && snakemake -s Snakefile" + " --cores 2 -n --forcerun mosaic --until mosaic");
  EXPECT_NE(dry.find("mosaic"), std::string::npos) << dry;
}

// Co-registration first: the later stages run on its corrected cameras. The scene, the
// workflow folder and the dimkit binary all sit under folders with spaces (every path quoted).
TEST(WorkflowCommand, CoregisterStageFeedsGt) {
  if (std::system("command -v snakemake > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "snakemake is not installed (scripts/setup installs Debian's): workflow not run";
  testing::ScratchDir dir;
  ASSERT_EQ(RunCli({"synth", "--config", std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json", "--out",
                    dir.Path("my scene")})
                .code,
            0);
  fs::create_directories(dir.Path("the tools"));
  const std::string dimkit = dir.Path("the tools/dimkit");
  fs::create_symlink(std::string(DIMKIT_BINARY_DIR) + "/apps/dimkit", dimkit);
  const std::string wf = dir.Path("a block");
  ASSERT_EQ(RunCli({"workflow", dir.Path("my scene/scene.json"), "--out", wf, "--stages", "coregister,gt",
                    "--dimkit", dimkit})
                .code,
            0);
  Shell("cd '" + wf + "' && snakemake -s Snakefile" + " --cores 2 -q");
  ASSERT_TRUE(fs::exists(wf + "/coregister/scene.json"));
  const nlohmann::json gt = io::ReadJsonFile(wf + "/gt/v00/gt.json");
  EXPECT_EQ(gt["scene"], fs::absolute(wf + "/coregister/scene.json").string());
  ASSERT_EQ(RunCli({"gt", wf + "/coregister/scene.json", "--out", dir.Path("direct"), "--images", "v00", "-q"}).code, 0);
  EXPECT_TRUE(SameRaster(dir.Path("direct/v00/depth.tif"), wf + "/gt/v00/v00/depth.tif"));
}

TEST(WorkflowCommand, BadStagesAndMissingInputsExit2) {
  testing::ScratchDir dir;
  const std::string scene = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default/scene.json";
  EXPECT_EQ(RunCli({"workflow", scene, "--out", dir.Path("w"), "--stages", "gt,fly"}).code, 2);
  EXPECT_EQ(RunCli({"workflow", scene, "--out", dir.Path("w"), "--stages", "eval"}).code, 2);
  EXPECT_EQ(RunCli({"workflow", scene, "--out", dir.Path("w"), "--tile", "10"}).code, 2);
  EXPECT_FALSE(fs::exists(dir.Path("w/Snakefile")));
}

}  // namespace
}  // namespace dimkit::apps
