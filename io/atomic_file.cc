#include "io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <csignal>

#include <fcntl.h>
#include <sys/syscall.h>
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
std::atomic<bool> g_is_folder[kMaxTemps];
std::mutex g_table_mutex;

int Register(const std::string& path, bool folder = false) {
  std::lock_guard<std::mutex> lock(g_table_mutex);
  for (int i = 0; i < kMaxTemps; ++i) {
    if (!g_used[i] && path.size() < sizeof(g_temps[i])) {
      std::memcpy(g_temps[i], path.c_str(), path.size() + 1);
      g_is_folder[i] = folder;
      g_used[i] = true;
      return i;
    }
  }
  return -1;  // table full: the file is still cleaned on normal exits
}

void Unregister(int slot) {
  if (slot >= 0) g_used[slot] = false;
}

// Removes a staging folder from the signal handler. Only system calls (open, getdents64,
// unlink, rmdir, close): opendir / readdir allocate, and a signal that lands inside malloc
// then deadlocks on the allocator's lock (CI caught a match child asleep on a futex 60 s after
// SIGTERM). Entries are read into a buffer on the stack; a pass that removed something is
// repeated, since removing entries while reading a directory may skip others.
struct LinuxDirent64 {
  uint64_t d_ino;
  int64_t d_off;
  unsigned short d_reclen;
  unsigned char d_type;
  char d_name[1];
};

void RemoveTree(char* path, size_t len) {
  const int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    unlink(path);
    return;
  }
  // At most 8 passes: an entry that cannot be removed must not keep the handler looping.
  bool removed = true;
  for (int pass = 0; removed && pass < 8; ++pass) {
    removed = false;
    lseek(fd, 0, SEEK_SET);
    alignas(8) char buf[2048];
    long n;
    while ((n = syscall(SYS_getdents64, fd, buf, sizeof buf)) > 0) {
      for (long off = 0; off < n;) {
        const LinuxDirent64* e = reinterpret_cast<const LinuxDirent64*>(buf + off);
        off += e->d_reclen;
        if (std::strcmp(e->d_name, ".") == 0 || std::strcmp(e->d_name, "..") == 0) continue;
        const size_t k = std::strlen(e->d_name);
        if (len + 1 + k + 1 > 4096) continue;
        path[len] = '/';
        std::memcpy(path + len + 1, e->d_name, k + 1);
        RemoveTree(path, len + 1 + k);
        path[len] = '\0';
        removed = true;
      }
    }
  }
  close(fd);
  rmdir(path);
}

// While an OutputSet commits, a signal only records itself; Commit() handles it once done.
std::atomic<int> g_defer{0};
std::atomic<int> g_pending{0};

void OnSignal(int sig) {
  if (g_defer > 0) {
    g_pending = sig;
    return;
  }
  static char buffer[4096];
  for (int i = 0; i < kMaxTemps; ++i) {
    if (!g_used[i]) continue;
    if (g_is_folder[i]) {
      const size_t n = std::strlen(g_temps[i]);
      std::memcpy(buffer, g_temps[i], n + 1);
      RemoveTree(buffer, n);
    } else {
      unlink(g_temps[i]);
    }
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

std::atomic<unsigned> g_counter{0};

}  // namespace

bool IsStagedPath(const std::string& path) {
  const std::string p = fs::absolute(path).lexically_normal().string();
  std::lock_guard<std::mutex> lock(g_table_mutex);
  for (int i = 0; i < kMaxTemps; ++i) {
    if (!g_used[i]) continue;
    const size_t n = std::strlen(g_temps[i]);
    if (p.compare(0, n, g_temps[i]) != 0) continue;
    if (p.size() == n || (g_is_folder[i] && p[n] == '/')) return true;
  }
  return false;
}

AtomicOutput::AtomicOutput(std::string final_path)
    : final_path_(std::move(final_path)), staged_(IsStagedPath(final_path_)) {
  if (staged_) {
    std::error_code ec;
    const fs::path p(final_path_);
    if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
    DIMKIT_REQUIRE(!ec, final_path_, ": cannot create folder '", p.parent_path().string(), "': ", ec.message());
    temp_path_ = final_path_;
  } else {
    temp_path_ = set_.File(final_path_);
  }
}

void AtomicOutput::Commit() {
  if (!staged_) set_.Commit();
}

namespace {
// True when the folder holds no file, only (possibly) empty folders: what Snakemake leaves when it
// makes a job's output folders before running it.
bool HoldsNoFile(const fs::path& dir) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (!it->is_directory(ec)) return false;
  return !ec;
}

// True when every file under the folder has one of the extensions (lower case, with the dot).
bool OnlyExtensions(const fs::path& dir, const std::vector<std::string>& extensions) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_directory(ec)) continue;
    const std::string ext = LowerExtension(it->path().string());
    if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) return false;
  }
  return !ec;
}

std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}
}  // namespace

void OutputSet::MakeFolders(const fs::path& dir, const std::string& what) {
  std::vector<fs::path> missing;
  std::error_code ec;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  DIMKIT_REQUIRE(!ec, what, ": cannot create folder '", dir.string(), "': ", ec.message());
  created_.insert(created_.end(), missing.rbegin(), missing.rend());
}

std::string OutputSet::File(const std::string& final_path) {
  Entry e;
  e.final_path = fs::absolute(final_path).lexically_normal();
  for (const Entry& o : entries_)
    DIMKIT_REQUIRE(o.final_path != e.final_path, final_path, ": written twice by one command");
  std::error_code ec;
  MakeFolders(e.final_path.parent_path(), final_path);
  DIMKIT_REQUIRE(!fs::is_directory(e.final_path, ec), final_path, ": is a folder (expected a file name)");
  const std::string tag = std::to_string(getpid()) + "-" + std::to_string(g_counter++);
  const std::string name = e.final_path.filename().string();
  e.temp = e.final_path.parent_path() / StrCat(".partial-", tag, "-", name);
  e.old = e.final_path.parent_path() / StrCat(".", name, ".old-", tag);
  e.slot = Register(e.temp.string());
  entries_.push_back(std::move(e));
  return entries_.back().temp.string();
}

std::string OutputSet::Folder(const std::string& final_dir, const std::string& marker,
                              const std::vector<std::string>& replaceable_extensions) {
  Entry e;
  e.folder = true;
  e.final_path = fs::absolute(final_dir).lexically_normal();
  if (e.final_path.filename().empty()) e.final_path = e.final_path.parent_path();
  for (const Entry& o : entries_)
    DIMKIT_REQUIRE(o.final_path != e.final_path, final_dir, ": written twice by one command");
  std::error_code ec;
  if (fs::exists(e.final_path, ec)) {
    DIMKIT_REQUIRE(fs::is_directory(e.final_path, ec), e.final_path.string(), ": exists and is not a folder");
    // Only an empty folder or an earlier output of the same command is replaced.
    const bool ours = HoldsNoFile(e.final_path) || (!marker.empty() && fs::exists(e.final_path / marker, ec)) ||
                      (!replaceable_extensions.empty() && OnlyExtensions(e.final_path, replaceable_extensions));
    DIMKIT_REQUIRE(ours, e.final_path.string(), ": the folder holds files but no ",
                   marker.empty() ? std::string("other than ") + Joined(replaceable_extensions) : marker,
                   " (not an earlier output): refusing to replace it");
  }
  MakeFolders(e.final_path.parent_path(), e.final_path.string());
  const std::string tag = std::to_string(getpid()) + "-" + std::to_string(g_counter++);
  const std::string name = e.final_path.filename().string();
  e.temp = e.final_path.parent_path() / StrCat(".", name, ".staging-", tag);
  e.old = e.final_path.parent_path() / StrCat(".", name, ".old-", tag);
  fs::create_directories(e.temp, ec);
  DIMKIT_REQUIRE(!ec, e.temp.string(), ": cannot create the staging folder: ", ec.message());
  e.slot = Register(e.temp.string(), /*folder=*/true);
  entries_.push_back(std::move(e));
  return entries_.back().temp.string();
}

OutputSet::~OutputSet() {
  std::error_code ec;
  for (Entry& e : entries_) {
    if (!committed_) fs::remove_all(e.temp, ec);
    Unregister(e.slot);
  }
  // The folders made for outputs that never came: deepest first, each only when empty (another
  // command may have put something there meanwhile).
  if (!committed_)
    for (auto it = created_.rbegin(); it != created_.rend(); ++it)
      if (fs::is_empty(*it, ec)) fs::remove(*it, ec);
}

void OutputSet::Commit() {
  DIMKIT_REQUIRE(!committed_, "internal: an output set committed twice");
  // SIGINT / SIGTERM wait until every output is in place (or every earlier one is back).
  ++g_defer;
  std::vector<bool> had(entries_.size(), false), moved(entries_.size(), false);
  std::string failure;
  for (size_t i = 0; i < entries_.size() && failure.empty(); ++i) {
    Entry& e = entries_[i];
    std::error_code ec;
    if (!e.folder && !fs::exists(e.temp, ec)) {
      failure = StrCat(e.final_path.string(), ": was never written (internal error)");
      break;
    }
    had[i] = fs::exists(fs::symlink_status(e.final_path, ec));
    if (had[i] && !e.folder && fs::is_directory(fs::symlink_status(e.final_path, ec))) {
      // A folder appeared where a file goes: never move (and then remove) a folder for a file.
      had[i] = false;
      failure = StrCat(e.final_path.string(), ": is a folder (expected a file name)");
      break;
    }
    if (had[i]) {
      fs::rename(e.final_path, e.old, ec);
      if (ec) {
        had[i] = false;
        failure = StrCat(e.final_path.string(), ": cannot move the earlier output aside: ", ec.message());
        break;
      }
    }
    fs::rename(e.temp, e.final_path, ec);
    if (ec) {
      failure = StrCat(e.final_path.string(), ": cannot move the finished output into place: ", ec.message());
      break;
    }
    moved[i] = true;
  }
  std::error_code ec;
  if (!failure.empty()) {
    // Back to the earlier state: new outputs out (kept as temporaries, removed below), old in.
    for (size_t i = 0; i < entries_.size(); ++i) {
      if (moved[i]) fs::rename(entries_[i].final_path, entries_[i].temp, ec);
      if (had[i]) fs::rename(entries_[i].old, entries_[i].final_path, ec);
    }
  } else {
    committed_ = true;
    for (size_t i = 0; i < entries_.size(); ++i) {
      Entry& e = entries_[i];
      Unregister(e.slot);
      // The earlier outputs, moved aside, are now what an interrupt must clean up.
      e.slot = had[i] ? Register(e.old.string(), /*folder=*/true) : -1;
    }
  }
  --g_defer;
  if (const int sig = g_pending.exchange(0)) OnSignal(sig);  // an interrupt came during the moves
  if (!failure.empty()) throw Error(failure);
  for (size_t i = 0; i < entries_.size(); ++i) {
    if (had[i]) fs::remove_all(entries_[i].old, ec);
    Unregister(entries_[i].slot);
    entries_[i].slot = -1;
  }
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
