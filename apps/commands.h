// The dimkit command line with its work linked in: what tests, benchmarks and the demo call, so
// that every command is testable without spawning a process. The dimkit binary itself parses
// with the light part alone (apps/cli.h) and loads the work on first use (apps/main.cc).
#pragma once

#include <iosfwd>
#include <string>

#include "apps/cli.h"

namespace dimkit::apps {

// Runs a parsed command here: sets --quiet and caps TBB at --threads for as long as it runs.
void RunInProcess(const std::string& command, const void* args, const GlobalFlags& global, std::ostream& out,
                  std::ostream& err);

// RunCli with RunInProcess: parses argv, runs the chosen subcommand, returns its exit code.
int RunDimkit(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace dimkit::apps
