#include "io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace dimkit::io {
namespace fs = std::filesystem;
namespace {

// A fixed table that the signal handler can walk without allocating.
constexpr int kMaxTemps = 256;
char g_temps[kMaxTemps][4096];
std::atomic<bool> g_used[kMaxTemps];
std::mutex g_table_mutex;

int Register(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_table_mutex);
  for (int i = 0; i < kMaxTemps; ++i) {
    if (!g_used[i] && path.size() < sizeof(g_temps[i])) {
      std::memcpy(g_temps[i], path.c_str(), path.size() + 1);
      g_used[i] = true;
      return i;
    }
  }
  return -1;  // table full: the file is still cleaned on normal exits
}

void Unregister(int slot) {
  if (slot >= 0) g_used[slot] = false;
}

void OnSignal(int sig) {
  for (int i = 0; i < kMaxTemps; ++i)
    if (g_used[i]) unlink(g_temps[i]);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

std::atomic<unsigned> g_counter{0};

}  // namespace

AtomicOutput::AtomicOutput(std::string final_path) : final_path_(std::move(final_path)) {
  const fs::path p(final_path_);
  std::error_code ec;
  if (p.has_parent_path()) {
    fs::create_directories(p.parent_path(), ec);
    DIMKIT_REQUIRE(!ec, final_path_, ": cannot create folder '", p.parent_path().string(),
                   "': ", ec.message());
  }
  // The temporary name keeps the final extension last so that extension-sniffing writers
  // (GDAL's drivers, PCL) behave the same as on the final name.
  temp_path_ = (p.parent_path() /
                (".partial-" + std::to_string(getpid()) + "-" + std::to_string(g_counter++) +
                 "-" + p.filename().string()))
                   .string();
  if (!p.has_parent_path()) temp_path_ = fs::path(temp_path_).filename().string();
  slot_ = Register(temp_path_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
  }
  Unregister(slot_);
}

void AtomicOutput::Commit() {
  std::error_code ec;
  fs::rename(temp_path_, final_path_, ec);
  if (ec) throw Error(StrCat(final_path_, ": cannot move the finished file into place: ",
                             ec.message()));
  committed_ = true;
}

void WriteTextFile(const std::string& path, const std::string& content) {
  AtomicOutput out(path);
  {
    std::ofstream f(out.TempPath(), std::ios::binary);
    DIMKIT_REQUIRE(f.good(), path, ": cannot open for writing");
    f << content;
    f.close();
    if (!f) throw Error(StrCat(path, ": write failed (disk full?)"));
  }
  out.Commit();
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  DIMKIT_REQUIRE(f.good(), path, ": cannot open (missing or unreadable)");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string HashFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  std::vector<char> buf(1 << 20);
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    for (std::streamsize i = 0; i < f.gcount(); ++i) {
      h ^= static_cast<uint8_t>(buf[i]);
      h *= 1099511628211ull;
    }
  }
  std::ostringstream s;
  s << "fnv1a64:" << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

void InstallInterruptCleanup() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace dimkit::io
