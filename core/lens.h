// Lens models: the distortion between a pinhole camera's ideal image and the real one, held in
// each tool's own parameters so that an import is exact rather than fitted.
//
// A PinholeCamera maps x_cam to the normalised ray (a, b) = (x/z, y/z); the lens maps (a, b) to a
// pixel (u, v) with the camera's fx, fy, cx, cy. Two families:
//  - normalised models (OpenCV, COLMAP's fisheyes and FOV, Metashape): (a, b) -> (a', b'), then
//    u = fx a' + cx, v = fy b' + cy. They are unchanged by crops and pyramid scales.
//  - MicMac: MicMac's chain acts on MicMac's pixels. The ideal pixel (fx a + cx, fy b + cy) goes to
//    MicMac's frame (native = frame_scale * pixel + frame offset), through the chain, and back.
//    Crops and pyramid scales move the frame (Cropped / Scaled), so the chain never changes.
// The formulas are in core/lens_impl.h, templated so that Ceres can differentiate them.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace dimkit {

enum class LensModel { kNone, kOpenCv, kOpenCvFisheye, kFov, kThinPrismFisheye, kMetashape, kMicmac };

// The names scene files use: "none", "opencv", "opencv_fisheye", "fov", "thin_prism_fisheye",
// "metashape", "micmac".
std::string LensModelName(LensModel model);
std::optional<LensModel> LensModelFromName(const std::string& name);
// The coefficient names of a normalised model, in the order of Lens::c (empty for none, micmac).
const std::vector<std::string>& LensCoefficientNames(LensModel model);

// One term of a MicMac distortion chain, in MicMac pixels.
struct MicmacTerm {
  enum class Kind { kRadial, kFraser, kEbner, kDcBrown };
  Kind kind = Kind::kRadial;
  // Radial and Fraser: p' = p + (p - c) (k1 r^2 + k2 r^4 + ...), r = |p - c|, beyond rmax
  // continued linearly as MicMac's ElDistRadiale_PolynImpair does; Fraser adds
  // x += P1 (2 dx^2 + r^2) + 2 P2 dx dy + b1 dx + b2 dy, y += P2 (2 dy^2 + r^2) + 2 P1 dx dy.
  double cx = 0, cy = 0;
  std::vector<double> k;  // radial: k1, k2, ...; Ebner: its 12 parameters; DCBrown: its 14
  double p1 = 0, p2 = 0, b1 = 0, b2 = 0;
  double rmax = std::numeric_limits<double>::infinity();
  // Ebner: B (its state); DCBrown: F. Both act on MicMac's pixel coordinates as they are.
  double state = 0;
};

std::string MicmacTermName(MicmacTerm::Kind kind);  // "radial", "fraser", "ebner", "dcbrown"

struct Lens {
  LensModel model = LensModel::kNone;
  // Normalised models, in LensCoefficientNames order:
  //  opencv: k1 k2 p1 p2 k3 k4 k5 k6 (OpenCV's rational model; COLMAP's FULL_OPENCV);
  //  opencv_fisheye: k1 k2 k3 k4 (on theta = atan r);
  //  fov: omega;
  //  thin_prism_fisheye: k1 k2 p1 p2 k3 k4 sx1 sy1 (COLMAP's);
  //  metashape: k1 k2 k3 k4 p1 p2 p3 p4 b1 b2 (b1, b2 divided by f: u = cx + f x' + b1 x' + b2 y'
  //  becomes u = cx + f (x' (1 + b1/f) + y' b2/f)).
  std::array<double, 10> c{};
  // MicMac: the chain in the order it is applied (ideal -> image), then the affine OrIntImaM2C.
  std::vector<MicmacTerm> terms;
  bool has_affine = false;
  std::array<double, 6> affine{0, 1, 0, 0, 0, 1};  // x' = a0 + a1 x + a2 y, y' = a3 + a4 x + a5 y
  // eConvApero_DistC2M: the chain maps the image to the ideal pixel, so projecting inverts it.
  bool inverse = false;
  double frame_scale = 1, frame_x = 0, frame_y = 0;  // native = frame_scale * pixel + frame

  bool IsNone() const;
  // No lens, or OpenCV's with k4-k6 zero: what OpenCV's own functions (5 coefficients) hold.
  bool IsOpenCv() const;
  bool AllFinite() const;
  // The same lens for a window whose (0, 0) is pixel (x0, y0), or for a pyramid level s (pixel
  // centres: u_s = (u + 0.5) / s - 0.5).
  Lens Cropped(double x0, double y0) const;
  Lens Scaled(double s) const;
};

}  // namespace dimkit
