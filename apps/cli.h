// The dimkit command line without the work: every subcommand's flags, parsed into its XxxArgs
// (apps/args.h), then handed to a CommandRunner. This part links no heavy library (no GDAL,
// OpenCV, PCL, Ceres), so `dimkit --version` and `dimkit CMD --help` start in milliseconds;
// the runner is either the work linked in (RunDimkit, apps/commands.h: tests, the demo) or the
// module the dimkit binary loads on first use (apps/main.cc).
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace dimkit::apps {

// Exit codes of cli.md.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

// Flags every subcommand accepts (before or after its name).
struct GlobalFlags {
  bool quiet = false;  // no progress output on stderr
  int threads = 0;     // worker threads at most (0 = every core)
};

// Runs `command` (its name in apps/command_list.h) on its parsed arguments: `args` points to the
// command's XxxArgs. Throws what the command throws (InputError for what a user can cause).
using CommandRunner = std::function<void(const std::string& command, const void* args,
                                         const GlobalFlags& global, std::ostream& out,
                                         std::ostream& err)>;

// Parses argv and runs the chosen subcommand through `run`; maps exceptions to exit codes
// (InputError and usage errors -> 2 with one line on err, anything else -> 1).
int RunCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
           const CommandRunner& run);

}  // namespace dimkit::apps
