#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace dimkit {
namespace {
std::atomic<bool> g_quiet{false};
}

Progress::Progress(std::string label, int64_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled),
      last_draw_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { Done(); }

bool Progress::DefaultEnabled() { return !g_quiet && isatty(STDERR_FILENO); }
void Progress::SetQuiet(bool quiet) { g_quiet = quiet; }

void Progress::Advance(int64_t n) {
  done_ += n;
  if (enabled_) Draw(false);
}

void Progress::Done() {
  if (!enabled_ || finished_) return;
  Draw(true);
  std::fputc('\n', stderr);
  finished_ = true;
}

void Progress::Draw(bool force) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  // Redraw at most 10 times a second: a terminal write per point would dominate the work.
  if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const int64_t done = done_.load();
  if (total_ > 0) {
    std::fprintf(stderr, "\r%s: %5.1f%% (%lld/%lld)", label_.c_str(),
                 100.0 * static_cast<double>(done) / static_cast<double>(total_),
                 static_cast<long long>(done), static_cast<long long>(total_));
  } else {
    std::fprintf(stderr, "\r%s: %lld", label_.c_str(), static_cast<long long>(done));
  }
  std::fflush(stderr);
}

}  // namespace dimkit
