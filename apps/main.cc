// The dimkit binary: the light command line (apps/cli.h) and, once a command is parsed, the
// module that does the work (libdimkit_commands.so beside this binary: GDAL, OpenCV, PCL, Ceres
// and the rest), loaded then and only then. `dimkit --version` and `dimkit CMD --help` so load
// no heavy library: with them linked in, the dynamic loader spent ~0.2 s on every start.
#include <iostream>
#include <string>

#include "apps/cli.h"
#include "apps/module_abi.h"
#include "core/error.h"
#include "core/module.h"

namespace {

void RunThroughModule(const std::string& command, const void* args, const dimkit::apps::GlobalFlags& global,
                      std::ostream& out, std::ostream& err) {
  static const auto entry = reinterpret_cast<dimkit::apps::ModuleEntry>(
      dimkit::LoadModuleSymbol(dimkit::apps::kModuleFile, dimkit::apps::kModuleEntrySymbol));
  std::string message;
  const int code = entry(command.c_str(), args, &global, &out, &err, &message);
  if (code == dimkit::apps::kExitBadInput) throw dimkit::InputError(message);
  if (code != dimkit::apps::kExitOk) throw dimkit::Error(message);
}

}  // namespace

int main(int argc, char** argv) {
  return dimkit::apps::RunCli(argc, argv, std::cout, std::cerr, &RunThroughModule);
}
