// Fitting OpenCV's lens model (fx, fy, cx, cy, k1, k2, p1, p2, k3) to another projection: for
// camera models whose distortion dimkit's pinhole cannot hold exactly (a distortion centre away
// from the principal point, affine terms, more radial terms), the best OpenCV model over the
// image and how far it stays from the original, in pixels.
#pragma once

#include <functional>

#include <Eigen/Core>

#include "core/camera.h"

namespace dimkit {

struct OpenCvIntrinsics {
  double fx = 1, fy = 1, cx = 0, cy = 0;
  OpenCvDistortion distortion;
  Eigen::Vector2d Project(double a, double b) const;  // normalised ray (x/z, y/z) -> pixel
};

struct LensFit {
  OpenCvIntrinsics model;
  double max_residual_px = 0, rms_residual_px = 0;
  int samples = 0;
};

// `project` maps a normalised ray (a, b) to the original model's pixel. The rays sampled are
// those `start` sends to a 41 x 31 grid over the width x height image (edges included), so the
// fit covers the image; Levenberg-Marquardt from `start`.
LensFit FitLensModel(const std::function<Eigen::Vector2d(double a, double b)>& project, int width, int height,
                     const OpenCvIntrinsics& start);

}  // namespace dimkit
