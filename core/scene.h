// Scene: the manifest of formats.md, in memory. Paths are absolute (io/ resolves them against
// the manifest's folder on load), so a Scene can be passed around without its file.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace dimkit {

struct SceneImage {
  std::string id;
  std::string image_path;
  std::string camera_path;
};

struct Scene {
  std::string name;
  std::string crs;                  // empty = local frame (RPC images are then refused)
  std::optional<double> gsd;        // metres per pixel, when the manifest states it
  std::vector<SceneImage> images;
  std::vector<std::string> lidar;   // point cloud files (LAS, PLY, PCD, XYZ)
  std::string gcp_ground;           // empty when the manifest has no "gcp"
  std::string gcp_observations;
  std::string source_path;          // the manifest file this scene was read from, if any

  // Index of the image with this id, or -1.
  int FindImage(const std::string& id) const {
    for (size_t i = 0; i < images.size(); ++i)
      if (images[i].id == id) return static_cast<int>(i);
    return -1;
  }
};

// A ground control (or check) point: world coordinates in metres, optional standard deviations.
struct GroundPoint {
  enum class Role { kGcp, kCheck };
  std::string id;
  double x = 0, y = 0, z = 0;
  std::optional<double> sx, sy, sz;
  Role role = Role::kGcp;
};

// One image observation of a ground point: pixel coordinates (centre of top-left pixel = 0, 0).
struct GcpObservation {
  std::string id;
  std::string image;
  double u = 0, v = 0;
  double su = 0.5;  // standard deviation in pixels
};

}  // namespace dimkit
