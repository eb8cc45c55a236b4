// PLY and PCD go through PCL, whose io library pulls VTK: some 45 shared libraries that cost
// every dimkit process ~90 ms to load (bench/startup_bench.py). They live in their own module,
// libdimkit_pcl.so (io/pcl_module.cc), loaded the first time a PLY or PCD file is read or
// written. What crosses the boundary: C++ types built from the same tree, no exceptions.
#pragma once

#include <string>

#include "core/point_cloud.h"

namespace dimkit::io {

struct PclModuleApi {
  // Each returns 0, or 2 (the file's fault: InputError) / 1 (anything else) with *error set.
  // format: 0 = PLY, 1 = PCD. write writes `path` as it is (the caller renames it into place).
  int (*read)(const char* path, int format, PointCloud* cloud, std::string* error);
  int (*write)(const char* path, const PointCloud* cloud, int format, std::string* error);
};

constexpr const char* kPclModuleFile = "libdimkit_pcl.so";
constexpr const char* kPclModuleEntry = "dimkit_pcl_module";
using PclModuleEntry = const PclModuleApi* (*)();

// The module, loaded once (beside the running binary, else in the build tree); Error when absent.
const PclModuleApi& PclModule();

}  // namespace dimkit::io
