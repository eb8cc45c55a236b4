// gt's output folder is staged and swapped in whole (issue #25): a failure or an interrupt leaves
// the earlier complete result (or nothing), never a mix, and no staging folder behind; a folder
// that is not an earlier gt output is never replaced.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "tests/robustness/robustness_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

// Nothing but the final folder next to it: no .gt.staging-* / .gt.old-*.
int Leftovers(const std::string& parent) { return int(testing::Temporaries(parent).size()); }

TEST(Robustness, GtFolderIsOldOrNewNeverAMix) {
  testing::ScratchDir dir;
  ASSERT_FALSE(testing::TinyScene(dir).empty());
  const std::string scene = dir.Path("s/scene.json"), gt = dir.Path("out/gt");
  ASSERT_EQ(RunCli({"gt", scene, "--out", gt, "--images", "v00", "-q"}).code, 0);
  const std::string before = io::ReadTextFile(gt + "/gt.json"), depth = io::ReadTextFile(gt + "/v00/depth.tif");
  // A run that fails part way (--report with a truth folder missing v01's depth) leaves the
  // earlier result as it was.
  fs::remove(dir.Path("s/truth/depth/v01.tif"));
  const auto failed = RunCli({"gt", scene, "--out", gt, "--images", "v00,v01", "--report", "-q"});
  EXPECT_EQ(failed.code, 2) << failed.err;
  EXPECT_EQ(io::ReadTextFile(gt + "/gt.json"), before);
  EXPECT_EQ(io::ReadTextFile(gt + "/v00/depth.tif"), depth);
  EXPECT_FALSE(fs::exists(gt + "/v01"));
  EXPECT_EQ(Leftovers(dir.Path("out")), 0);
  // A successful run replaces it whole.
  ASSERT_EQ(RunCli({"gt", scene, "--out", gt, "--images", "v01", "-q"}).code, 0);
  EXPECT_TRUE(fs::exists(gt + "/v01/depth.tif"));
  EXPECT_FALSE(fs::exists(gt + "/v00"));
  EXPECT_EQ(Leftovers(dir.Path("out")), 0);
  // A folder that is not an earlier gt output is refused, before any work.
  fs::create_directories(dir.Path("home"));
  std::ofstream(dir.Path("home/notes.txt")) << "mine";
  const auto home = RunCli({"gt", scene, "--out", dir.Path("home"), "--images", "v00"});
  EXPECT_EQ(home.code, 2);
  EXPECT_NE(home.err.find("no gt.json (not an earlier output): refusing to replace it"), std::string::npos) << home.err;
  EXPECT_EQ(io::ReadTextFile(dir.Path("home/notes.txt")), "mine");
}

TEST(Robustness, AnInterruptedGtLeavesTheEarlierResultAndNoStaging) {
  if (!fs::exists(testing::DimkitBinary())) GTEST_SKIP() << testing::DimkitBinary() << " not built";
  testing::ScratchDir dir;
  ASSERT_EQ(RunCli({"synth", "--out", dir.Path("s"), "-q"}).code, 0);  // the default scene: gt takes seconds
  const std::string scene = dir.Path("s/scene.json"), gt = dir.Path("out/gt");
  ASSERT_EQ(RunCli({"gt", scene, "--out", gt, "--images", "v00", "-q"}).code, 0);
  const std::string before = io::ReadTextFile(gt + "/gt.json");
  for (int sig : {SIGINT, SIGTERM}) {
    const pid_t pid = testing::StartDimkit({"-q", "gt", scene, "--out", gt});
    ASSERT_GE(pid, 0);
    // Signal as soon as a view of the new run has landed in the staging folder.
    bool staged = false;
    for (int i = 0; i < 4000 && !staged; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(dir.Path("out"), ec))
        if (e.path().filename().string().rfind(".gt.staging-", 0) == 0 && fs::exists(e.path() / "v00" / "depth.tif", ec))
          staged = true;
    }
    EXPECT_TRUE(staged) << "no view was staged";
    ASSERT_TRUE(testing::Interrupt(pid, sig)) << "gt finished before the signal: make the scene bigger";
    EXPECT_EQ(io::ReadTextFile(gt + "/gt.json"), before) << sig;
    EXPECT_FALSE(fs::exists(gt + "/v01")) << sig;
    EXPECT_EQ(Leftovers(dir.Path("out")), 0) << sig;
  }
}

}  // namespace
}  // namespace dimkit
