// Cameras: the one interface every module projects through.
//
// Project(X) maps a world point (metres, double) to (u, v, value): pixel column u, row v with the
// centre of the top-left pixel at (0, 0), and value = depth along the optical axis (pinhole) or
// ellipsoidal height in metres (RPC). Unproject is its inverse for a given value.
// Batch versions take interleaved xyz / uvd arrays and are what the GT pipeline uses for millions
// of Lidar points; a failed projection (behind the camera, outside the RPC's domain) yields NaN.
#pragma once

#include <array>
#include <limits>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>

#include <Eigen/Core>

#include "core/lens.h"

namespace dimkit {

class Camera {
 public:
  virtual ~Camera() = default;

  // "pinhole" or "rpc".
  virtual std::string Model() const = 0;
  virtual int Width() const = 0;
  virtual int Height() const = 0;

  // Returns false when X cannot be projected (behind a pinhole camera, RPC failure); *uvd is
  // then left unspecified.
  virtual bool Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvd) const = 0;
  // World point seen at pixel (u, v) with the given depth (pinhole) or height (RPC).
  virtual Eigen::Vector3d Unproject(double u, double v, double value) const = 0;

  // n points, xyz[3i..3i+2] -> uvd[3i..3i+2]; NaN triples where Project fails.
  virtual void ProjectBatch(const double* xyz, size_t n, double* uvd) const;
  // n pixels, uvd[3i..3i+2] -> xyz[3i..3i+2].
  virtual void UnprojectBatch(const double* uvd, size_t n, double* xyz) const;

  // True when the per-pixel value is a height (RPC) rather than a depth (pinhole).
  virtual bool ValueIsHeight() const { return false; }
};

// The camera of a window [x0, x0 + width) x [y0, y0 + height) of another camera's image: pixel
// (u, v) of the window is (u + x0, v + y0) of the whole. A pinhole becomes a pinhole with its
// principal point moved (exact); other models are wrapped. Tiled matching runs on these.
std::unique_ptr<Camera> CropCamera(std::shared_ptr<const Camera> whole, int x0, int y0, int width, int height);

// OpenCV's lens model (its five coefficients; the formula is core/opencv_lens.h), as formats.md
// names them. One name for this model everywhere: "opencv" in files, OpenCv* in code.
struct OpenCvDistortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool IsZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};
// In OpenCV's order {k1, k2, p1, p2, k3, k4, k5, k6}, for OpenCvDistort.
inline std::array<double, 8> OpenCvArray(const OpenCvDistortion& d) { return {d.k1, d.k2, d.p1, d.p2, d.k3, 0, 0, 0}; }
// The lens holding exactly these five coefficients (model opencv, or none when all are zero).
Lens OpenCvLens(const OpenCvDistortion& d);

// Pinhole camera of formats.md: x_cam = R (X - C), camera x right, y down, z forward;
// (a, b) = (x/z, y/z) through the lens (core/lens.h) to the pixel; with OpenCV's model
// u = fx a' + cx, v = fy b' + cy.
//
// A lens polynomial turns over outside the region it was fitted on, and beyond that radius it
// maps rays far outside the image back into it. The camera finds the radius (in (a, b)) where
// the lens stops being one-to-one and refuses projections beyond it: Project returns false,
// Unproject returns NaN for pixels whose ray lies beyond it.
class PinholeCamera : public Camera {
 public:
  PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                const OpenCvDistortion& distortion, const Eigen::Matrix3d& cam_from_world_rotation,
                const Eigen::Vector3d& center);
  // A camera with any lens (a separate name: a braced {} argument stays a OpenCvDistortion).
  static PinholeCamera WithLens(int width, int height, double fx, double fy, double cx, double cy, const Lens& lens,
                                const Eigen::Matrix3d& cam_from_world_rotation, const Eigen::Vector3d& center);

  std::string Model() const override { return "pinhole"; }
  int Width() const override { return width_; }
  int Height() const override { return height_; }
  bool Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvd) const override;
  Eigen::Vector3d Unproject(double u, double v, double depth) const override;
  void ProjectBatch(const double* xyz, size_t n, double* uvd) const override;

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  const Lens& lens() const { return lens_; }
  // OpenCV's five coefficients when lens().IsOpenCv(), zeros otherwise.
  OpenCvDistortion distortion() const;
  // World-to-camera rotation R.
  const Eigen::Matrix3d& rotation() const { return rotation_; }
  // Camera centre C in world coordinates (metres).
  const Eigen::Vector3d& center() const { return center_; }
  // Unit viewing direction (camera +z) in world coordinates.
  Eigen::Vector3d ViewDirection() const { return rotation_.row(2).transpose(); }
  // Largest |(a, b)| the lens is one-to-one within (infinity without distortion).
  double valid_radius() const { return valid_radius_; }

  // The same camera on a window of its image, or at pyramid level s (LevelSize pixels, pixel
  // centres (u + 0.5) / s - 0.5): exact for every lens.
  PinholeCamera Cropped(int x0, int y0, int width, int height) const;
  PinholeCamera Scaled(int s, int width, int height) const;
  // The same intrinsics and lens at another pose.
  PinholeCamera WithPose(const Eigen::Matrix3d& cam_from_world_rotation, const Eigen::Vector3d& center) const;

  // Normalised undistorted coordinates (a, b) -> distorted ((u - cx) / fx, (v - cy) / fy).
  Eigen::Vector2d Distort(const Eigen::Vector2d& ab) const;
  // Inverse of Distort by Newton iteration (to ~1e-15); NaN where it has no solution within the
  // valid radius.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& ab_distorted) const;
  // Empty when the lens inverts over the whole image (checked on a grid of pixels and along its
  // border, to 1e-6 px); otherwise what fails and where.
  std::string LensProblem() const;

 private:
  struct KeepRadius {};
  PinholeCamera(KeepRadius, double radius, int width, int height, double fx, double fy, double cx, double cy,
                const Lens& lens, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& center);
  void CheckIntrinsics() const;
  double FindValidRadius() const;

  int width_, height_;
  double fx_, fy_, cx_, cy_;
  Lens lens_;
  bool opencv_ = true;  // the lens is OpenCV's five coefficients (or none): the fast path
  OpenCvDistortion opencv_coefficients_;
  double valid_radius_ = std::numeric_limits<double>::infinity();
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d center_;
};

// RPC00B coefficients (the 90 numbers of a _RPC.TXT / RPB file), in GDAL's convention: pixel 0
// is the corner of the top-left pixel. Ground = (longitude, latitude, ellipsoidal height), WGS84.
struct RpcCoefficients {
  double line_off = 0, samp_off = 0, lat_off = 0, long_off = 0, height_off = 0;
  double line_scale = 1, samp_scale = 1, lat_scale = 1, long_scale = 1, height_scale = 1;
  std::array<double, 20> line_num{}, line_den{}, samp_num{}, samp_den{};
};
// Why these coefficients cannot describe a camera ("" when they can): a coefficient that is not
// finite, a zero scale, or a denominator whose 20 terms are all zero. Each reader of RPC files
// refuses such coefficients where it reads them, naming its file and this.
std::string RpcProblem(const RpcCoefficients& rpc);

// The image-space bias of an RPC image, the one formula (RpcCamera, the tie-point solve of
// gt/rpc_tie_points and the GCP solve of gt/coregister): (u', v') = (u, v) after the RPC moved
// by u' = u + c0 + c1 u + c2 v, v' = v + c3 + c4 u + c5 v. Templated for Ceres' jets; linear in
// c, so its derivative by c is the row RpcBiasRow(u, v) for u' (c0..c2) and for v' (c3..c5).
using RpcBias = std::array<double, 6>;
template <typename T, typename C>
inline void ApplyRpcBias(const C& c, const T& u0, const T& v0, T* u, T* v) {
  *u = u0 + c[0] + c[1] * u0 + c[2] * v0;
  *v = v0 + c[3] + c[4] * u0 + c[5] * v0;
}
inline std::array<double, 3> RpcBiasRow(double u0, double v0) { return {1, u0, v0}; }

// RPC camera on GDAL's RPC transformer. World X, Y, Z in the scene CRS are converted to WGS84
// (lon, lat, ellipsoidal height) through PROJ without ballpark transformations, so a missing
// geoid grid or datum shift is an error rather than a silent offset.
// correction: u' = u + c0 + c1 u + c2 v, v' = v + c3 + c4 u + c5 v (image space, after the RPC).
class RpcCamera : public Camera {
 public:
  RpcCamera(int width, int height, const RpcCoefficients& rpc, const std::string& world_crs,
            const std::array<double, 6>& correction = {0, 0, 0, 0, 0, 0});
  ~RpcCamera() override;
  RpcCamera(const RpcCamera&) = delete;
  RpcCamera& operator=(const RpcCamera&) = delete;

  std::string Model() const override { return "rpc"; }
  int Width() const override { return width_; }
  int Height() const override { return height_; }
  bool ValueIsHeight() const override { return true; }
  bool Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvh) const override;
  Eigen::Vector3d Unproject(double u, double v, double height) const override;
  void ProjectBatch(const double* xyz, size_t n, double* uvh) const override;
  void UnprojectBatch(const double* uvh, size_t n, double* xyz) const override;

  const RpcCoefficients& coefficients() const { return rpc_; }
  const std::array<double, 6>& correction() const { return correction_; }
  const std::string& world_crs() const { return world_crs_; }

 private:
  void ApplyCorrection(double* u, double* v) const;
  void RemoveCorrection(double* u, double* v) const;

  int width_, height_;
  RpcCoefficients rpc_;
  std::string world_crs_;
  std::array<double, 6> correction_;
  // GDAL transformer and OGR transformations are not thread-safe: guard them.
  mutable std::mutex mutex_;
  void* transformer_ = nullptr;          // GDAL RPC transformer
  void* world_to_wgs84_ = nullptr;       // OGRCoordinateTransformation*
  void* wgs84_to_world_ = nullptr;
};

}  // namespace dimkit
