// Shared by the libFuzzer targets (tests/fuzz/*_fuzz.cc, built by scripts/fuzz): a per-process
// scratch folder in /dev/shm, the fuzzed bytes written as the files a reader opens, and the rule
// every target follows: any bytes give a result or an InputError; anything else escaping the
// reader (a raw library exception, std::bad_alloc), a crash, a sanitizer report, a hang or an
// allocation beyond libFuzzer's -malloc_limit_mb is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"

namespace dimkit::fuzz {

// A folder of this process, emptied for each input.
inline const std::string& Scratch() {
  static const std::string dir = "/dev/shm/dimkit-fuzz-" + std::to_string(getpid());
  return dir;
}

inline void ResetScratch() {
  std::error_code ec;
  std::filesystem::remove_all(Scratch(), ec);
  std::filesystem::create_directories(Scratch(), ec);
}

inline std::string WriteFile(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = Scratch() + "/" + name;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();  // the scratch folder itself failed: not a finding about the reader
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

// Splits the input into `n` parts at the separator line "\n%%\n" (text formats); missing parts
// are empty. Seeds are written the same way (tests/fuzz/README.md).
inline std::vector<std::string> SplitParts(const uint8_t* data, size_t size, int n) {
  std::vector<std::string> parts;
  const std::string all(reinterpret_cast<const char*>(data), size);
  size_t start = 0;
  for (int i = 0; i < n - 1; ++i) {
    const size_t at = all.find("\n%%\n", start);
    if (at == std::string::npos) break;
    parts.push_back(all.substr(start, at - start + 1));
    start = at + 4;
  }
  parts.push_back(all.substr(std::min(start, all.size())));
  parts.resize(size_t(n));
  return parts;
}

// Runs `read`; an InputError is the expected answer to a bad file.
template <typename F>
void ExpectResultOrInputError(F&& read) {
  try {
    read();
  } catch (const InputError&) {
  }
}

}  // namespace dimkit::fuzz
