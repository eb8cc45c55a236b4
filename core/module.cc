#include "core/module.h"

#include <dlfcn.h>

#include <filesystem>

#include "core/error.h"

namespace dimkit {
namespace fs = std::filesystem;

void* LoadModuleSymbol(const std::string& file, const char* symbol, const std::vector<std::string>& more_dirs) {
  std::vector<fs::path> dirs;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(self.parent_path());
  for (const std::string& d : more_dirs) dirs.emplace_back(d);
  std::string tried;
  for (const fs::path& dir : dirs) {
    const fs::path path = dir / file;
    if (!fs::exists(path)) {
      tried += (tried.empty() ? "" : ", ") + path.string();
      continue;
    }
    // RTLD_LOCAL: the module's copies of dimkit's static libraries stay its own.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw Error(StrCat("cannot load ", path.string(), ": ", dlerror()));
    void* f = dlsym(handle, symbol);
    if (!f) throw Error(StrCat(path.string(), ": no ", symbol));
    return f;
  }
  throw Error(StrCat("no ", file, " in ", tried.empty() ? std::string("any folder") : tried,
                     " (dimkit's modules are installed beside the binary)"));
}

}  // namespace dimkit
