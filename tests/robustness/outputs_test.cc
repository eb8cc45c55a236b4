// Several outputs of one command land together or not at all (issue #25): io::OutputSet itself
// (commit, clean-up, roll-back, signals), then the commands that write more than one file,
// interrupted at many points: every output is either all of the earlier run or all of the new
// one, never a mix, and no temporary file is left.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "tests/robustness/robustness_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;
using testing::RunInterrupted;
using testing::Temporaries;

void Put(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

TEST(OutputSet, CommitsEveryFileTogetherAndCleansUpWhenNotCommitted) {
  testing::ScratchDir dir;
  Put(dir.Path("a.txt"), "old a");
  Put(dir.Path("sub/b.txt"), "old b");
  {
    io::OutputSet set;
    Put(set.File(dir.Path("a.txt")), "new a");
    Put(set.File(dir.Path("sub/b.txt")), "new b");
    EXPECT_EQ(io::ReadTextFile(dir.Path("a.txt")), "old a");  // nothing moves before Commit()
    // Destroyed uncommitted (an exception): the earlier files stay, the temporaries go.
  }
  EXPECT_EQ(io::ReadTextFile(dir.Path("a.txt")), "old a");
  EXPECT_EQ(io::ReadTextFile(dir.Path("sub/b.txt")), "old b");
  EXPECT_TRUE(Temporaries(dir.Root().string()).empty());
  {
    io::OutputSet set;
    Put(set.File(dir.Path("a.txt")), "new a");
    Put(set.File(dir.Path("sub/b.txt")), "new b");
    const std::string staged = set.Folder(dir.Path("tree"), "marker.json");
    Put(staged + "/marker.json", "{}");
    set.Commit();
  }
  EXPECT_EQ(io::ReadTextFile(dir.Path("a.txt")), "new a");
  EXPECT_EQ(io::ReadTextFile(dir.Path("sub/b.txt")), "new b");
  EXPECT_TRUE(fs::exists(dir.Path("tree/marker.json")));
  EXPECT_TRUE(Temporaries(dir.Root().string()).empty());
  io::OutputSet twice;
  twice.File(dir.Path("a.txt"));
  EXPECT_INPUT_ERROR(twice.File(dir.Path("./a.txt")), "written twice");
  EXPECT_INPUT_ERROR(twice.File(dir.Path("sub")), "is a folder");
}

TEST(OutputSet, AFailedMovePutsEveryEarlierOutputBack) {
  testing::ScratchDir dir;
  Put(dir.Path("a.txt"), "old a");
  Put(dir.Path("c.txt"), "old c");
  io::OutputSet set;
  Put(set.File(dir.Path("a.txt")), "new a");
  Put(set.File(dir.Path("b.txt")), "new b");
  Put(set.File(dir.Path("c.txt")), "new c");
  // c.txt becomes a folder holding a file before the commit: its move fails after a and b moved.
  fs::remove(dir.Path("c.txt"));
  Put(dir.Path("c.txt/inside"), "x");
  EXPECT_THROW(set.Commit(), Error);
  EXPECT_EQ(io::ReadTextFile(dir.Path("a.txt")), "old a");
  EXPECT_FALSE(fs::exists(dir.Path("b.txt")));
  EXPECT_TRUE(fs::is_directory(dir.Path("c.txt")));
}

TEST(OutputSet, AFolderHoldingOtherFilesIsNeverReplaced) {
  testing::ScratchDir dir;
  Put(dir.Path("cams/v00.json"), "{}");
  Put(dir.Path("cams/notes.txt"), "mine");
  io::OutputSet set;
  EXPECT_INPUT_ERROR(set.Folder(dir.Path("cams"), "", {".json"}), "refusing to replace it");
  fs::remove(dir.Path("cams/notes.txt"));
  EXPECT_NO_THROW(set.Folder(dir.Path("cams"), "", {".json"}));  // camera files alone: replaceable
}

TEST(OutputSet, ASignalBeforeCommitRemovesTheTemporariesAndKeepsTheEarlierFiles) {
  testing::ScratchDir dir;
  Put(dir.Path("a.txt"), "old a");
  for (int sig : {SIGINT, SIGTERM}) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      io::InstallInterruptCleanup();
      io::OutputSet set;
      Put(set.File(dir.Path("a.txt")), "new a");
      Put(set.Folder(dir.Path("tree"), "") + "/x.txt", "new");
      raise(sig);
      _exit(0);  // not reached: the handler re-raises with the default action
    }
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << status;
    EXPECT_EQ(io::ReadTextFile(dir.Path("a.txt")), "old a");
    EXPECT_FALSE(fs::exists(dir.Path("tree")));
    EXPECT_TRUE(Temporaries(dir.Root().string()).empty()) << Temporaries(dir.Root().string())[0];
  }
}

// What an output file holds, or "" when absent.
std::string Content(const std::string& path) { return fs::exists(path) ? io::ReadTextFile(path) : std::string(); }

// A sidecar without what changes from run to run: every "...seconds" field, at any depth.
void WithoutTimings(nlohmann::json* j) {
  if (j->is_object()) {
    for (auto it = j->begin(); it != j->end();) {
      const std::string& k = it.key();
      if (k.size() >= 7 && k.compare(k.size() - 7, 7, "seconds") == 0) {
        it = j->erase(it);
      } else {
        WithoutTimings(&it.value());
        ++it;
      }
    }
  } else if (j->is_array()) {
    for (auto& x : *j) WithoutTimings(&x);
  }
}

// The state of a command's outputs: each file's bytes (sidecars without their timings), and for
// folders every file under them.
std::string State(const std::vector<std::string>& paths) {
  std::string st;
  for (const std::string& p : paths) {
    if (fs::is_directory(p)) {
      std::vector<std::string> files;
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path().string());
      std::sort(files.begin(), files.end());
      for (const std::string& f : files) st += State({f});
    } else if (fs::path(p).extension() == ".json" && fs::exists(p)) {
      nlohmann::json j = nlohmann::json::parse(Content(p));
      WithoutTimings(&j);
      st += p + "=" + j.dump() + "\n";
    } else {
      st += p + "=" + std::to_string(std::hash<std::string>()(Content(p))) + "\n";
    }
  }
  return st;
}

// Runs `old_args` and `new_args` once each to learn both results, then `new_args` cut by
// SIGTERM at many points, each time from the old result: the outputs must be all old or all new.
void ExpectOldOrNew(const std::vector<std::string>& old_args, const std::vector<std::string>& new_args,
                    const std::vector<std::string>& outputs, const std::string& root) {
  ASSERT_EQ(RunCli(new_args).code, 0);
  const std::string fresh = State(outputs);
  ASSERT_EQ(RunCli(old_args).code, 0);
  const std::string old = State(outputs);
  ASSERT_NE(old, fresh);
  std::vector<std::string> cut = new_args;
  cut.insert(cut.begin(), "-q");
  int interrupted = 0;
  for (int ms = 5; ms < 600; ms += 40) {
    if (State(outputs) != old) ASSERT_EQ(RunCli(old_args).code, 0);
    interrupted += RunInterrupted(cut, std::chrono::milliseconds(ms));
    const std::string now = State(outputs);
    EXPECT_TRUE(now == old || now == fresh) << new_args[0] << ": a mix after a signal at " << ms << " ms";
    EXPECT_TRUE(Temporaries(root).empty()) << ms << " ms: " << Temporaries(root)[0];
  }
  EXPECT_GT(interrupted, 3) << new_args[0] << ": the runs finished before the signals: the test checks nothing";
}

// match (depth, confidence, sidecar), export-pairs (a staged folder) and fuse with --pairs-dir,
// each interrupted at many points of a run whose options differ from the earlier one.
TEST(Robustness, InterruptedCommandsLeaveEveryOutputOldOrEveryOutputNew) {
  if (!fs::exists(testing::DimkitBinary())) GTEST_SKIP() << testing::DimkitBinary() << " not built";
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  fs::create_directories(dir.Path("o"));
  const std::string out = dir.Path("o/d.tif"), conf = dir.Path("o/c.tif");
  ExpectOldOrNew({"match", scene, "--ref", "v01", "--out", out, "--confidence", conf, "--window", "5", "-q"},
                 {"match", scene, "--ref", "v01", "--out", out, "--confidence", conf, "--window", "7", "-q"},
                 {out, conf, dir.Path("o/d.json")}, dir.Path("o"));
  ExpectOldOrNew({"export-pairs", scene, "--out", dir.Path("o/pairs"), "--tile", "96", "--tile-overlap", "16", "-q"},
                 {"export-pairs", scene, "--out", dir.Path("o/pairs"), "--tile", "128", "--tile-overlap", "16", "-q"},
                 {dir.Path("o/pairs")}, dir.Path("o"));
  ExpectOldOrNew({"fuse", scene, "--ref", "v01", "--out", dir.Path("o/f.tif"), "--pairs-dir", dir.Path("o/p"), "-q"},
                 {"fuse", scene, "--ref", "v01", "--out", dir.Path("o/f.tif"), "--pairs-dir", dir.Path("o/p"),
                  "--window", "7", "-q"},
                 {dir.Path("o/f.tif"), dir.Path("o/f.json"), dir.Path("o/p")}, dir.Path("o"));
}

// Late failures of commands with several outputs leave nothing of the failed run.
TEST(Robustness, AFailingCommandWritesNoneOfItsOutputs) {
  testing::ScratchDir dir;
  const std::string scene = testing::TinyScene(dir);
  ASSERT_FALSE(scene.empty());
  ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("m.tif"), "-q"}).code, 0);
  // eval: its JSON cannot be written (its folder is a file): no error map, no histogram.
  Put(dir.Path("afile"), "x");
  const auto e = RunCli({"eval", "--pred", dir.Path("m.tif"), "--gt", dir.Path("s/truth/depth/v01.tif"), "--gsd", "0.16",
                         "--error-map", dir.Path("e/err.png"), "--histogram", dir.Path("e/h.csv"), "--json",
                         dir.Path("afile/e.json")});
  EXPECT_EQ(e.code, 2) << e.err;
  EXPECT_FALSE(fs::exists(dir.Path("e/err.png")));
  EXPECT_FALSE(fs::exists(dir.Path("e/h.csv")));
  // coregister: its report folder is a file: no corrected scene, no cameras.
  const auto c = RunCli({"coregister", scene, "--out", dir.Path("c/scene.json"), "--report", dir.Path("afile")});
  EXPECT_EQ(c.code, 2) << c.err;
  EXPECT_FALSE(fs::exists(dir.Path("c/scene.json")));
  EXPECT_FALSE(fs::exists(dir.Path("c/scene_cameras")));
  // Any output that is an existing folder: exit 2 before any work.
  fs::create_directories(dir.Path("folder.tif"));
  const auto m = RunCli({"match", scene, "--ref", "v01", "--out", dir.Path("folder.tif")});
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.err.find("is a folder"), std::string::npos) << m.err;
  EXPECT_TRUE(Temporaries(dir.Root().string()).empty());
}

}  // namespace
}  // namespace dimkit
