// COLMAP sparse models (cameras, images, points3D; text or binary), as COLMAP's documentation
// defines them, and their conversion to dimkit's pinhole cameras.
//
// COLMAP poses are world-to-camera, x_cam = R(q) X + t, with the camera axes of formats.md
// (x right, y down, z forward); its pixel coordinates put the centre of the top-left pixel at
// (0.5, 0.5), dimkit's at (0, 0), so principal points and observations move by -0.5 px.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/camera.h"
#include "core/similarity.h"

namespace dimkit::io {

struct ColmapCamera {
  uint32_t id = 0;
  std::string model;  // COLMAP's name: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, ...
  int width = 0, height = 0;
  std::vector<double> params;
  std::string source;  // where it was read: "DIR/cameras.txt:LINE" or "DIR/cameras.bin, record N"
};

struct ColmapImage {
  uint32_t id = 0;
  Eigen::Quaterniond q{1, 0, 0, 0};  // world-to-camera rotation (w, x, y, z)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  uint32_t camera_id = 0;
  std::string name;                  // the image file, relative to the image folder
  std::vector<Eigen::Vector2d> xy;   // keypoints, COLMAP pixels
  std::vector<int64_t> point3d;      // per keypoint, -1 when not triangulated
};

struct ColmapPoint {
  uint64_t id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::array<uint8_t, 3> rgb{};
  double error = 0;
  std::vector<std::pair<uint32_t, uint32_t>> track;  // (image id, keypoint index)
};

struct ColmapModel {
  std::map<uint32_t, ColmapCamera> cameras;
  std::vector<ColmapImage> images;
  std::vector<ColmapPoint> points;
  std::string encoding;  // "text" or "binary"
};

// Reads DIR/cameras, images, points3D (.txt, else .bin). points3D is optional. InputError naming
// the file, the line (text) or the record (binary) and what was expected.
ColmapModel ReadColmapModel(const std::string& dir);

// A similarity from 16 numbers, row-major; InputError (naming `what`) unless it is a similarity (orthogonal
// rotation with det +1 to 1e-6 after removing the scale, last row 0 0 0 1).
Similarity SimilarityFromMatrix(const std::vector<double>& m, const std::string& what);

// COLMAP's pixel convention: (0, 0) is the top-left corner of the top-left pixel, dimkit puts
// its centre there. The one place the half pixel is applied: principal points, keypoints and
// tie observations all go through it.
constexpr double kColmapToDimkitPx = -0.5;
inline Eigen::Vector2d ColmapToDimkitPixel(const Eigen::Vector2d& uv) {
  return uv + Eigen::Vector2d(kColmapToDimkitPx, kColmapToDimkitPx);
}

// dimkit's camera for an image: COLMAP's intrinsics (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL,
// RADIAL, OPENCV, and FULL_OPENCV when its rational terms are zero; others refused by name),
// principal point moved to dimkit's pixel convention, pose moved into the target frame.
PinholeCamera ColmapToPinhole(const ColmapCamera& camera, const ColmapImage& image, const Similarity& to_world,
                              const std::string& name);

}  // namespace dimkit::io

namespace dimkit::io {

struct ColmapErrorCheck {
  size_t points = 0;             // points whose whole track was reprojected
  double max_error_px = 0;       // largest recomputed mean reprojection error
  double max_difference_px = 0;  // largest |recomputed - COLMAP's stored error|
  uint64_t worst_point = 0;      // the point of max_difference_px
};
// Recomputes every 3D point's mean reprojection error (COLMAP's definition: the mean over its
// track of the pixel distance) through dimkit's cameras and compares it with the stored one.
// Points whose track names an image or keypoint absent from the model are refused.
ColmapErrorCheck CheckColmapPointErrors(const ColmapModel& model, const std::string& name);

}  // namespace dimkit::io
