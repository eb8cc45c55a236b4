// Helpers shared by the test suites: scratch folders, the optional ../shared data, and an
// assertion that a call throws a dimkit::InputError whose message mentions given words.
#pragma once

#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dimkit::testing {

// A fresh folder under the system temp dir, removed when the object dies.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("dimkit-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string Path(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& Root() const { return path_; }

 private:
  std::filesystem::path path_;
};

// ../shared/<sub> relative to the project root, or "" when absent (tests then GTEST_SKIP).
inline std::string SharedPath(const std::string& sub) {
  const std::filesystem::path p = std::filesystem::path(DIMKIT_SOURCE_DIR) / ".." / "shared" / sub;
  return std::filesystem::exists(p) ? std::filesystem::canonical(p).string() : std::string();
}

#define DIMKIT_SKIP_WITHOUT(path_var, what)                                        \
  if ((path_var).empty()) GTEST_SKIP() << "../shared/" << (what)                  \
                                       << " is absent: skipping the real-data test"

// EXPECT that `stmt` throws InputError and that its message contains every needle.
#define EXPECT_INPUT_ERROR(stmt, ...)                                               \
  do {                                                                              \
    try {                                                                           \
      stmt;                                                                         \
      ADD_FAILURE() << "expected InputError from: " #stmt;                          \
    } catch (const ::dimkit::InputError& e) {                                       \
      for (const std::string& needle : {__VA_ARGS__})                               \
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)           \
            << "message '" << e.what() << "' lacks '" << needle << "'";             \
    }                                                                               \
  } while (0)

}  // namespace dimkit::testing
