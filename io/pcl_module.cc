// Loads libdimkit_pcl.so (io/pcl_module.h) and calls it for PLY and PCD.
#include "io/pcl_module.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <vector>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"

namespace dimkit::io {
namespace fs = std::filesystem;

const PclModuleApi& PclModule() {
  static const PclModuleApi* api = nullptr;
  static std::once_flag once;
  std::call_once(once, [] {
    // Beside the running binary (an installed dimkit and its modules), else where the build
    // tree put it (tests, benchmarks).
    std::vector<fs::path> dirs;
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) dirs.push_back(self.parent_path());
    dirs.push_back(DIMKIT_MODULE_DIR);
    std::string tried;
    for (const fs::path& dir : dirs) {
      const fs::path path = dir / kPclModuleFile;
      if (!fs::exists(path)) {
        tried += (tried.empty() ? "" : ", ") + path.string();
        continue;
      }
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) throw Error(StrCat("cannot load ", path.string(), " (PLY / PCD support): ", dlerror()));
      auto entry = reinterpret_cast<PclModuleEntry>(dlsym(handle, kPclModuleEntry));
      if (!entry) throw Error(StrCat(path.string(), ": no ", kPclModuleEntry));
      api = entry();
      return;
    }
    throw Error(StrCat("PLY / PCD support is missing: no ", kPclModuleFile, " in ", tried));
  });
  if (!api) throw Error("PLY / PCD support could not be loaded (see the first error)");
  return *api;
}

namespace {

void Rethrow(int code, const std::string& error) {
  if (code == 2) throw InputError(error);
  if (code != 0) throw Error(error);
}

int FormatCode(CloudFormat format) { return format == CloudFormat::kPly ? 0 : 1; }

}  // namespace

PointCloud ReadPclCloud(const std::string& path, CloudFormat format) {
  PointCloud cloud;
  std::string error;
  Rethrow(PclModule().read(path.c_str(), FormatCode(format), &cloud, &error), error);
  return cloud;
}

void WritePclCloud(const std::string& path, const PointCloud& cloud, CloudFormat format) {
  AtomicOutput out(path);
  std::string error;
  Rethrow(PclModule().write(out.TempPath().c_str(), &cloud, FormatCode(format), &error), error);
  out.Commit();
}

}  // namespace dimkit::io
