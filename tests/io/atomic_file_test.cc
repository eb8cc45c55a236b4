#include "io/atomic_file.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit::io {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> n;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n.push_back(fs::relative(e.path(), dir).string());
  std::sort(n.begin(), n.end());
  return n;
}

TEST(AtomicOutput, IsAOneFileOutputSet) {
  testing::ScratchDir dir;
  WriteTextFile(dir.Path("a/b.txt"), "old");
  {
    AtomicOutput out(dir.Path("a/b.txt"));
    EXPECT_NE(out.TempPath(), dir.Path("a/b.txt"));
    EXPECT_EQ(fs::path(out.TempPath()).extension(), ".txt");  // drivers choose by the extension
    EXPECT_TRUE(IsStagedPath(out.TempPath()));
    std::ofstream(out.TempPath()) << "new";
    // Not committed: the earlier file stays, the temporary goes.
  }
  EXPECT_EQ(ReadTextFile(dir.Path("a/b.txt")), "old");
  EXPECT_EQ(Names(dir.Root()), (std::vector<std::string>{"a", "a/b.txt"}));
  {
    AtomicOutput out(dir.Path("a/b.txt"));
    std::ofstream(out.TempPath()) << "new";
    out.Commit();
  }
  EXPECT_EQ(ReadTextFile(dir.Path("a/b.txt")), "new");
  EXPECT_EQ(Names(dir.Root()), (std::vector<std::string>{"a", "a/b.txt"}));
}

TEST(AtomicOutput, WritesInPlaceWhatAnOutputSetStagesAlready) {
  testing::ScratchDir dir;
  OutputSet set;
  const std::string file = set.File(dir.Path("x.json"));
  const std::string folder = set.Folder(dir.Path("gt"), "gt.json");
  EXPECT_TRUE(IsStagedPath(file));
  EXPECT_TRUE(IsStagedPath(folder + "/v01/depth.tif"));
  EXPECT_FALSE(IsStagedPath(dir.Path("x.json")));
  {
    AtomicOutput inner(file);  // what every writer does with the path it is given
    EXPECT_EQ(inner.TempPath(), file);  // no temporary nested in the set's temporary
    std::ofstream(inner.TempPath()) << "{}";
    inner.Commit();
  }
  WriteTextFile(folder + "/v01/gt.json", "{}");
  WriteTextFile(folder + "/gt.json", "{}");
  for (const std::string& n : Names(dir.Root()))
    EXPECT_EQ(n.find(".partial-.partial-"), std::string::npos) << n;
  set.Commit();
  EXPECT_EQ(Names(dir.Root()), (std::vector<std::string>{"gt", "gt/gt.json", "gt/v01", "gt/v01/gt.json", "x.json"}));
}

}  // namespace
}  // namespace dimkit::io
