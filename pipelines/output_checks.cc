#include "pipelines/output_checks.h"

#include <filesystem>
#include <system_error>

#include <unistd.h>

#include "core/error.h"

namespace dimkit::pipelines {
namespace {
namespace fs = std::filesystem;

// The path with links and dots resolved as far as it exists.
fs::path Resolved(const std::string& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return a == b;
}

}  // namespace

void CheckOutputPaths(const NamedPaths& inputs, const NamedPaths& outputs) {
  std::vector<std::pair<std::string, fs::path>> in, out;
  for (const auto& [flag, p] : inputs)
    if (!p.empty()) in.emplace_back(flag, Resolved(p));
  for (const auto& [flag, p] : outputs)
    if (!p.empty()) out.emplace_back(flag, Resolved(p));
  for (size_t i = 0; i < out.size(); ++i) {
    for (const auto& [flag, p] : in)
      DIMKIT_REQUIRE(!SameFile(out[i].second, p), out[i].first, " ", out[i].second.string(), " is also ", flag,
                     ": writing it would destroy an input");
    for (size_t j = 0; j < i; ++j)
      DIMKIT_REQUIRE(!SameFile(out[i].second, out[j].second), out[i].first, " and ", out[j].first, " are the same file (",
                     out[i].second.string(), "): one would overwrite the other");
    std::error_code ec;
    DIMKIT_REQUIRE(!fs::is_directory(out[i].second, ec), out[i].first, " ", out[i].second.string(),
                   " is a folder (expected a file name)");
    fs::path dir = out[i].second.parent_path();
    while (!dir.empty() && !fs::exists(dir, ec)) dir = dir.parent_path();
    if (dir.empty()) dir = fs::current_path();
    DIMKIT_REQUIRE(fs::is_directory(dir, ec), out[i].first, " ", out[i].second.string(), ": ", dir.string(),
                   " is not a folder");
    DIMKIT_REQUIRE(::access(dir.c_str(), W_OK | X_OK) == 0, out[i].first, " ", out[i].second.string(), ": folder ",
                   dir.string(), " is not writable");
  }
}

NamedPaths SceneInputs(const Scene& scene, const std::string& manifest) {
  NamedPaths p{{"the scene", manifest}};
  for (const SceneImage& im : scene.images) {
    p.emplace_back("image " + im.id, im.image_path);
    p.emplace_back("the camera of " + im.id, im.camera_path);
  }
  for (const std::string& l : scene.lidar) p.emplace_back("the scene's Lidar", l);
  p.emplace_back("the scene's GCP file", scene.gcp_ground);
  p.emplace_back("the scene's GCP observations", scene.gcp_observations);
  return p;
}

}  // namespace dimkit::pipelines
