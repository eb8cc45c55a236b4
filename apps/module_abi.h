// What the dimkit binary (apps/main.cc) and its commands module (apps/module_entry.cc) agree
// on. Both are built together from one tree, so C++ types cross the boundary; exceptions do not:
// the module reports them as an exit code and a message, which the binary throws again.
#pragma once

#include <iosfwd>
#include <string>

#include "apps/cli.h"

namespace dimkit::apps {

constexpr const char* kModuleFile = "libdimkit_commands.so";
constexpr const char* kModuleEntrySymbol = "dimkit_run_command";

// Runs `command` on its parsed XxxArgs; returns kExitOk, or kExitBadInput / kExitFailure with
// *message set to what the exception said.
using ModuleEntry = int (*)(const char* command, const void* args, const GlobalFlags* global, std::ostream* out,
                            std::ostream* err, std::string* message);

}  // namespace dimkit::apps
