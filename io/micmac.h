// MicMac orientations (Ori-NAME/Orientation-IMAGE.xml and the calibration they name,
// AutoCal*.xml) and their conversion to dimkit's pinhole cameras.
//
// MicMac's conic model with the eConvApero_DistM2C convention: the rotation in CodageMatr maps
// camera to world (x_cam = M^T (X - C)), camera axes x right, y down, z forward; the ideal
// pixel is PP + F (x/z, y/z); distortions act on pixels, from a distortion centre, in the reverse
// of their listed order (radial: p + (p - c) (k1 r^2 + k2 r^4 + ...); Fraser's ModPhgrStd adds
// the decentric P1, P2 and the affine b1, b2); an internal orientation (OrIntImaM2C) maps the
// result last. dimkit reads MicMac pixels in its own convention (centre of the top-left pixel at
// (0, 0)).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "io/colmap.h"

namespace dimkit::io {

struct MicmacDistortion {
  std::string kind;  // "ModRad" or "ModPhgrStd"
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::vector<double> radial;  // k1, k2, ... in pixels^-2, ^-4, ...
  double p1 = 0, p2 = 0, b1 = 0, b2 = 0;
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const;
};

struct MicmacCalibration {
  std::string file;
  double f = 0;
  Eigen::Vector2d pp = Eigen::Vector2d::Zero();
  int width = 0, height = 0;
  std::vector<MicmacDistortion> distortions;  // as listed
};

struct MicmacOrientation {
  std::string image;  // from Orientation-IMAGE.xml
  std::string file;
  Eigen::Matrix3d cam_to_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  // OrIntImaM2C, when not the identity: pixel' = i00 + v10 * x + v01 * y.
  std::optional<Eigen::Matrix<double, 2, 3>> internal;
  MicmacCalibration calibration;
  // The original model: normalised ray (x/z, y/z) -> MicMac pixel.
  Eigen::Vector2d Project(double a, double b) const;
};

// Every Orientation-*.xml of an Ori- folder, with its calibration (FileInterne, resolved against
// the project folder, i.e. the Ori folder's parent, then the Ori folder; or an inline Interne).
// What the conversion cannot represent is refused by name: other conventions than
// eConvApero_DistM2C, non-stenope projections, angular rotation codings, ModUnif models.
std::vector<MicmacOrientation> ReadMicmacOrientations(const std::string& ori_dir);

struct MicmacConversion {
  PinholeCamera camera;
  bool exact = true;          // distortion held exactly (no fit)
  double max_residual_px = 0; // of the fit over the image, when not exact
};
// The largest distance allowed by default between MicMac's distortion and the fitted OpenCV
// lens (`import micmac --max-fit-residual`), pixels.
inline constexpr double kMaxFitResidualPx = 0.1;

// Exact when the distortion is at most one radial (up to 3 terms) or Fraser (no affine) model
// centred on the principal point and there is no internal orientation; fitted otherwise, and
// refused (InputError naming the files and the residual) when the fit stays farther than
// `max_residual_px` from MicMac's model anywhere on the image.
MicmacConversion MicmacToPinhole(const MicmacOrientation& o, const Similarity& to_world, double max_residual_px);

}  // namespace dimkit::io
