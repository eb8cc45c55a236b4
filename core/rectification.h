// Calibrated epipolar rectification of a pinhole pair, shared by the matcher's epipolar prior
// (matching/priors) and the training-pair export (gt/training_pairs), so that a network trained
// on exported pairs sees the geometry it is later applied in.
//
// OpenCV's stereoRectify (Bouguet) with the lens distortion folded into the same maps. When the
// baseline runs along the rectified columns (stereoRectify then rectifies vertically), the
// rectified images are turned a quarter clockwise so that disparities always run along rows.
#pragma once

#include <functional>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/raster.h"

namespace dimkit {

// One image of a pair in an aligned geometry: where each aligned pixel comes from in the native
// image (to resample the native image), and where each native pixel lies in the aligned image
// (to bring aligned results back). NaN = nowhere.
struct AlignMaps {
  RasterF to_x, to_y;      // aligned size
  RasterF from_x, from_y;  // native size
};

// Maps of a w x h native image and an aw x ah aligned one from the two point functions
// native -> aligned (`forward`) and aligned -> native (`inverse`); native pixels whose aligned
// position falls outside [0, aw - 1] x [0, ah - 1] get NaN.
using PointMap = std::function<void(double x, double y, double* u, double* v)>;
AlignMaps BuildAlignMaps(int w, int h, int aw, int ah, const PointMap& forward, const PointMap& inverse);

// A quarter turn clockwise of an image of height h: (x, y) -> (h - 1 - y, x), and back.
inline void QuarterTurn(double x, double y, int h, double* xa, double* ya) {
  *xa = h - 1 - y;
  *ya = x;
}
inline void QuarterUnturn(double xa, double ya, int h, double* x, double* y) {
  *x = ya;
  *y = h - 1 - xa;
}

class RectifiedPair {
 public:
  // `alpha` as stereoRectify's: 1 keeps every native pixel inside the rectified image (black
  // borders), 0 keeps only valid rectified pixels (zoomed in). `turn` forces the quarter turn.
  RectifiedPair(const PinholeCamera& first, const PinholeCamera& second, double alpha = 1.0, bool turn = false);

  // Size of the aligned (rectified, possibly turned) images; both share it.
  int Width() const { return turned_ ? height_ : width_; }
  int Height() const { return turned_ ? width_ : height_; }
  bool Turned() const { return turned_; }
  double Focal() const { return focal_; }        // rectified focal length, pixels
  double Baseline() const { return baseline_; }  // distance between the centres, metres
  // True when disparities run along the aligned rows (always, unless `turn` was forced on a
  // pair rectified along rows).
  bool DisparitiesAlongRows() const { return vertical_ == turned_; }
  // +1 when a point's aligned column in the first image exceeds that in the second (the first
  // is the left image: disparity x_first - x_second = Focal() Baseline() / z > 0), else -1.
  // Meaningful when DisparitiesAlongRows().
  int DisparitySign() const { return sign_; }

  // Maps of image i (0 = first, 1 = second) for its native camera.
  AlignMaps Maps(int i) const;
  // World point -> aligned (x, y) of image i and the depth z along the rectified axis; false
  // behind the camera.
  bool ProjectAligned(int i, const Eigen::Vector3d& X, Eigen::Vector3d* xyz) const;
  // Aligned (x, y) of image i at depth z along the rectified axis -> world point (the inverse
  // of ProjectAligned).
  Eigen::Vector3d UnprojectAligned(int i, double x, double y, double z) const;
  // Rectifying homography of image i: undistorted native pixel -> rectified pixel (before the
  // turn), row-major.
  const Eigen::Matrix3d& Homography(int i) const { return homography_[i]; }
  // World-to-rectified-camera rotation (common to both) and the intrinsics of the rectified
  // images before the turn.
  const Eigen::Matrix3d& Rotation() const { return rotation_; }
  const Eigen::Matrix3d& K() const { return k_; }

 private:
  PinholeCamera first_, second_;
  int width_, height_;
  bool vertical_;  // stereoRectify rectified along columns (the baseline runs along them)
  bool turned_;
  int sign_ = 1;
  double focal_ = 0, baseline_ = 0;
  Eigen::Matrix3d rotation_, k_;
  Eigen::Matrix3d homography_[2];
  Eigen::Matrix3d rect_rotation_[2];  // camera i -> rectified (stereoRectify's R1, R2)
  Eigen::Matrix<double, 3, 4> projection_[2];  // rectified first-camera frame -> image i (P1, P2)
};

}  // namespace dimkit
