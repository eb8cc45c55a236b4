// Progress on stderr for long work: a one-line bar when stderr is a terminal, nothing otherwise
// (logs and CI stay clean) or when quiet. Thread-safe Advance so parallel loops can report.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace dimkit {

class Progress {
 public:
  // total <= 0: unknown total (a counter is shown instead of a percentage).
  Progress(std::string label, int64_t total, bool enabled);
  ~Progress();
  void Advance(int64_t n = 1);
  void Done();

  // True when stderr is a terminal and the process was not asked to be quiet.
  static bool DefaultEnabled();
  static void SetQuiet(bool quiet);

 private:
  void Draw(bool force);

  std::string label_;
  int64_t total_;
  bool enabled_;
  std::atomic<int64_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_draw_;
  bool finished_ = false;
};

}  // namespace dimkit
