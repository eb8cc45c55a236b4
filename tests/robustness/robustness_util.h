// Shared by the suites of tests/robustness: a probe table's row, the tiny synthetic scene most
// probes run on, the temporaries an interrupted or failed command must not leave, and a dimkit
// child process cut by a signal.
#pragma once

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit::testing {

// A hostile command line and a fragment its one-line message must hold.
struct Probe {
  std::vector<std::string> args;
  std::string fragment;
};

// The command line as one string, for failure messages.
inline std::string CommandLine(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += a + " ";
  return s;
}

inline int LineCount(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// data-samples/tiny.json synthesised into dir/name; its scene.json, or "" (with a failure) when
// synth failed.
inline std::string TinyScene(const ScratchDir& dir, const std::string& name = "s") {
  const CliResult r = RunCli({"synth", "--config", std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json",
                              "--out", dir.Path(name), "-q"});
  if (r.code != 0) {
    ADD_FAILURE() << "synth failed: " << r.err;
    return "";
  }
  return dir.Path(name + "/scene.json");
}

// Names under `root` (recursively) that are temporaries of an output: .partial-*, *.staging-*,
// *.old-*.
inline std::vector<std::string> Temporaries(const std::string& root) {
  std::vector<std::string> t;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(root, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    const std::string n = it->path().filename().string();
    if (n.rfind(".partial-", 0) == 0 || n.find(".staging-") != std::string::npos || n.find(".old-") != std::string::npos)
      t.push_back(it->path().string());
  }
  return t;
}

// The built dimkit binary (the suites run the command line in-process; signals need a process).
inline std::string DimkitBinary() { return std::string(DIMKIT_BINARY_DIR) + "/apps/dimkit"; }

// Starts the dimkit binary on `args`; its pid.
inline pid_t StartDimkit(const std::vector<std::string>& args) {
  const std::string binary = DimkitBinary();
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv = {const_cast<char*>(binary.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Sends `sig` to `pid` and waits for it; true when the signal ended it. A child still alive
// 60 s after the signal is a hang (the suite once timed out in ctest here): it is killed and
// reported with the kernel's view of each of its threads, instead of blocking the suite.
inline bool Interrupt(pid_t pid, int sig) {
  kill(pid, sig);
  int status = 0;
  for (int waited_ms = 0; waitpid(pid, &status, WNOHANG) == 0; waited_ms += 20) {
    if (waited_ms > 60000) {
      std::string threads;
      const std::string task = "/proc/" + std::to_string(pid) + "/task";
      std::error_code ec;
      for (const auto& t : std::filesystem::directory_iterator(task, ec)) {
        std::ifstream wchan(t.path() / "wchan"), stat(t.path() / "stat");
        std::string w, st;
        std::getline(wchan, w);
        std::getline(stat, st);
        threads += "\n  thread " + t.path().filename().string() + " wchan " + w + " stat " + st.substr(0, 80);
      }
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      ADD_FAILURE() << "dimkit child " << pid << " still running 60 s after signal " << sig << ":" << threads;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFSIGNALED(status);
}

// Runs `args` as a child process and sends it SIGTERM after `delay`; true when it died of it.
inline bool RunInterrupted(const std::vector<std::string>& args, std::chrono::milliseconds delay) {
  const pid_t pid = StartDimkit(args);
  std::this_thread::sleep_for(delay);
  return Interrupt(pid, SIGTERM);
}

}  // namespace dimkit::testing
