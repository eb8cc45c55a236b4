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

// What an option takes, in words, from CLI11's type name ("INT", "UINT", "FLOAT", "TEXT"...).
std::string Expected(const CLI::Option& opt) {
  const std::string t = opt.get_type_name();
  auto word = [&t]() -> std::string {
    if (t.rfind("UINT", 0) == 0) return "a whole number >= 0";
    if (t.rfind("INT", 0) == 0) return "an integer";
    if (t.rfind("FLOAT", 0) == 0 || t.rfind("NUMBER", 0) == 0) return "a number";
    if (t.rfind("BOOLEAN", 0) == 0) return "true or false";
    return t.empty() ? std::string("a value") : t;
  };
  const int n = opt.get_items_expected_max();
  if (n > 1 && n < 1000) return StrCat(n, " comma-separated values, each ", word());
  return word();
}

// A parse error as one line: the flag, what it takes and what it got where CLI11 says "Could not
// convert", and where the usage is.
std::string ParseErrorLine(const CLI::App& app, const CLI::ParseError& e) {
  std::string msg = e.what();
  const CLI::App* sub = nullptr;
  for (const CLI::App* s : app.get_subcommands()) sub = s;
  const std::string convert = "Could not convert: ";
  const size_t eq = msg.find(" = ");
  if (msg.rfind(convert, 0) == 0 && eq != std::string::npos) {
    const std::string name = msg.substr(convert.size(), eq - convert.size()), value = msg.substr(eq + 3);
    const CLI::Option* opt = sub ? sub->get_option_no_throw(name) : nullptr;
    if (!opt) opt = app.get_option_no_throw(name);
    if (opt) msg = StrCat(name, ": expected ", Expected(*opt), ", got '", value, "'");
  }
  for (char& c : msg)
    if (c == '\n') c = ' ';
  return StrCat(msg, " (see 'dimkit ", sub ? sub->get_name() + " " : std::string(), "--help')");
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
    err << "dimkit: " << ParseErrorLine(app, e) << "\n";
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
