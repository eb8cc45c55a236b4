// The dimkit command line: one executable, a table of subcommands. Each subcommand registers its
// flags on a CLI11 sub-app and a callback that calls library code; RunDimkit is what main() and
// the tests call, so every command is testable without spawning a process.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace dimkit::apps {

// Exit codes of cli.md.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

struct CommandSpec {
  const char* name;
  const char* summary;
  // Adds flags to `sub` and sets its callback. `out` is where results go (stdout in main), `err`
  // where warnings go (stderr in main).
  std::function<void(CLI::App* sub, std::ostream* out, std::ostream* err)> setup;
};

// The table of subcommands, in the order `dimkit --help` lists them.
const std::vector<CommandSpec>& Commands();

// Parses argv, runs the chosen subcommand, maps exceptions to exit codes (InputError and usage
// errors -> 2 with one line on err, anything else -> 1).
int RunDimkit(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

// Subcommand registrations (one file each).
void SetupInfo(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupSynth(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupDemo(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupEval(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupGt(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupCoregister(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupReport(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupMatch(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupStereo(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupFuse(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupExportPairs(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupConvert(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupImport(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupMosaic(CLI::App* sub, std::ostream* out, std::ostream* err);
void SetupWorkflow(CLI::App* sub, std::ostream* out, std::ostream* err);

}  // namespace dimkit::apps
