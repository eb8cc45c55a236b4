// Output paths checked before any work: no output may be one of the inputs (the same file after
// resolving links and relative paths), no two outputs may share a path, and every output's
// folder must be writable (its nearest existing ancestor, when the folder is still to be made).
// Each failure is an InputError naming the flags involved.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/scene.h"

namespace dimkit::pipelines {

// (flag or role, path); empty paths are skipped.
using NamedPaths = std::vector<std::pair<std::string, std::string>>;

void CheckOutputPaths(const NamedPaths& inputs, const NamedPaths& outputs);

// The files a scene names: its manifest, each image and camera, its Lidar and GCP files.
NamedPaths SceneInputs(const Scene& scene, const std::string& manifest);

}  // namespace dimkit::pipelines
