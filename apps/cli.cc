#include "apps/cli.h"

#include <memory>
#include <ostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "core/error.h"
#include "core/version.h"

namespace dimkit::apps {

namespace {

// One subcommand: its flags bound to a fresh XxxArgs; the callback runs it once parsed.
template <typename Args>
void AddCommand(CLI::App* app, const char* name, const char* summary, void (*add_flags)(CLI::App*, Args*),
                GlobalFlags* global, const CommandRunner* run, std::ostream* out, std::ostream* err) {
  CLI::App* sub = app->add_subcommand(name, summary);
  // Accepted before or after the subcommand: `dimkit --quiet gt ...` or `dimkit gt ... --quiet`.
  sub->add_flag("--quiet,-q", global->quiet, "no progress output on stderr");
  sub->add_option("--threads", global->threads, "worker threads at most (0 = every core)");
  auto args = std::make_shared<Args>();
  add_flags(sub, args.get());
  const std::string command = name;
  sub->callback([args, command, global, run, out, err] { (*run)(command, args.get(), *global, *out, *err); });
}

}  // namespace

int RunCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err, const CommandRunner& run) {
  CLI::App app{"dimkit: ground truth, dense matching and evaluation for aerial and satellite imagery"};
  app.name("dimkit");
  app.require_subcommand(1);
  const std::string version = StrCat("dimkit ", Version());
  app.set_version_flag("--version", version);
  GlobalFlags global;
  app.add_flag("--quiet,-q", global.quiet, "no progress output on stderr")->configurable(false);
  app.add_option("--threads", global.threads,
                 "worker threads at most (0 = every core); what a scheduler grants a job");
#define DIMKIT_COMMAND(name, Type, summary) \
  AddCommand<Type##Args>(&app, name, summary, &Add##Type##Flags, &global, &run, &out, &err);
#include "apps/command_list.h"
#undef DIMKIT_COMMAND
  app.parse_complete_callback([&] {
    if (global.threads < 0) throw CLI::ValidationError("--threads", "expected 0 (every core) or a positive count");
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    out << version << "\n";
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // Subcommand help: CLI11 raises CallForHelp from within the sub-app, handled above; any other
    // parse error is bad usage.
    err << "dimkit: " << e.what() << "\n";
    err << "run 'dimkit --help' or 'dimkit <command> --help' for usage\n";
    return kExitBadInput;
  } catch (const InputError& e) {
    err << "dimkit: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    err << "dimkit: error: " << e.what() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace dimkit::apps
