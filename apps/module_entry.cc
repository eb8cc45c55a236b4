// The entry point of libdimkit_commands.so (apps/module_abi.h): every command's work, loaded by
// the dimkit binary once a command is parsed.
#include <ostream>
#include <string>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/module_abi.h"
#include "core/error.h"
#include "io/atomic_file.h"

extern "C" __attribute__((visibility("default"))) int dimkit_run_command(
    const char* command, const void* args, const dimkit::apps::GlobalFlags* global, std::ostream* out,
    std::ostream* err, std::string* message) {
  // Temporary files are this module's to clean up on SIGINT / SIGTERM.
  dimkit::io::InstallInterruptCleanup();
  try {
    dimkit::apps::RunInProcess(command, args, *global, *out, *err);
    return dimkit::apps::kExitOk;
  } catch (const dimkit::InputError& e) {
    *message = e.what();
    return dimkit::apps::kExitBadInput;
  } catch (const CLI::ParseError& e) {
    *message = e.what();
    return dimkit::apps::kExitBadInput;
  } catch (const std::exception& e) {
    *message = e.what();
    return dimkit::apps::kExitFailure;
  }
}

// The module's entry must match the type the binary calls it through.
static_assert(std::is_same_v<decltype(&dimkit_run_command), dimkit::apps::ModuleEntry>);
