// The dimkit binary: the light command line (apps/cli.h) and, once a command is parsed, the
// module that does the work (libdimkit_commands.so beside this binary: GDAL, OpenCV, PCL, Ceres
// and the rest), loaded then and only then. `dimkit --version` and `dimkit CMD --help` so load
// no heavy library: with them linked in, the dynamic loader spent ~0.2 s on every start.
#include <dlfcn.h>

#include <filesystem>
#include <iostream>
#include <string>

#include "apps/cli.h"
#include "apps/module_abi.h"
#include "core/error.h"

namespace {

std::string ModulePath() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ((ec ? std::filesystem::path(".") : self.parent_path()) / dimkit::apps::kModuleFile).string();
}

void RunThroughModule(const std::string& command, const void* args, const dimkit::apps::GlobalFlags& global,
                      std::ostream& out, std::ostream& err) {
  static dimkit::apps::ModuleEntry entry = [] {
    const std::string path = ModulePath();
    // RTLD_LOCAL: the module's copies of dimkit's libraries stay its own.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle)
      throw dimkit::Error(dimkit::StrCat("cannot load ", path, " (dimkit's commands, installed beside the binary): ",
                                         dlerror()));
    auto* f = reinterpret_cast<dimkit::apps::ModuleEntry>(dlsym(handle, dimkit::apps::kModuleEntrySymbol));
    if (!f) throw dimkit::Error(dimkit::StrCat(path, ": no ", dimkit::apps::kModuleEntrySymbol));
    return f;
  }();
  std::string message;
  const int code = entry(command.c_str(), args, &global, &out, &err, &message);
  if (code == dimkit::apps::kExitBadInput) throw dimkit::InputError(message);
  if (code != dimkit::apps::kExitOk) throw dimkit::Error(message);
}

}  // namespace

int main(int argc, char** argv) {
  return dimkit::apps::RunCli(argc, argv, std::cout, std::cerr, &RunThroughModule);
}
