#include "core/camera.h"

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

#include "core/opencv_lens.h"
#include "core/error.h"
#include "core/lens_impl.h"

namespace dimkit {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Below this many points a batch runs serially: TBB's start-up cost would dominate.
constexpr size_t kParallelGrain = 16384;
}  // namespace

void Camera::ProjectBatch(const double* xyz, size_t n, double* uvd) const {
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d out;
    if (Project(Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), &out)) {
      uvd[3 * i] = out.x(); uvd[3 * i + 1] = out.y(); uvd[3 * i + 2] = out.z();
    } else {
      uvd[3 * i] = uvd[3 * i + 1] = uvd[3 * i + 2] = kNaN;
    }
  }
}

void Camera::UnprojectBatch(const double* uvd, size_t n, double* xyz) const {
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d X = Unproject(uvd[3 * i], uvd[3 * i + 1], uvd[3 * i + 2]);
    xyz[3 * i] = X.x(); xyz[3 * i + 1] = X.y(); xyz[3 * i + 2] = X.z();
  }
}

namespace {
class WindowCamera : public Camera {
 public:
  WindowCamera(std::shared_ptr<const Camera> whole, int x0, int y0, int w, int h)
      : whole_(std::move(whole)), x0_(x0), y0_(y0), w_(w), h_(h) {}
  std::string Model() const override { return whole_->Model(); }
  int Width() const override { return w_; }
  int Height() const override { return h_; }
  bool ValueIsHeight() const override { return whole_->ValueIsHeight(); }
  bool Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvd) const override {
    if (!whole_->Project(X, uvd)) return false;
    (*uvd)[0] -= x0_;
    (*uvd)[1] -= y0_;
    return true;
  }
  Eigen::Vector3d Unproject(double u, double v, double value) const override {
    return whole_->Unproject(u + x0_, v + y0_, value);
  }
  void ProjectBatch(const double* xyz, size_t n, double* uvd) const override {
    whole_->ProjectBatch(xyz, n, uvd);
    for (size_t i = 0; i < n; ++i) uvd[3 * i] -= x0_, uvd[3 * i + 1] -= y0_;
  }
  void UnprojectBatch(const double* uvd, size_t n, double* xyz) const override {
    std::vector<double> whole(uvd, uvd + 3 * n);
    for (size_t i = 0; i < n; ++i) whole[3 * i] += x0_, whole[3 * i + 1] += y0_;
    whole_->UnprojectBatch(whole.data(), n, xyz);
  }

 private:
  std::shared_ptr<const Camera> whole_;
  double x0_, y0_;
  int w_, h_;
};
}  // namespace

std::unique_ptr<Camera> CropCamera(std::shared_ptr<const Camera> whole, int x0, int y0, int width, int height) {
  DIMKIT_REQUIRE(width > 0 && height > 0 && x0 >= 0 && y0 >= 0 && x0 + width <= whole->Width() &&
                     y0 + height <= whole->Height(),
                 "window ", x0, ",", y0, ",", width, ",", height, " is not inside the ", whole->Width(), " x ",
                 whole->Height(), " image");
  if (const auto* p = dynamic_cast<const PinholeCamera*>(whole.get()))
    return std::make_unique<PinholeCamera>(p->Cropped(x0, y0, width, height));
  return std::make_unique<WindowCamera>(std::move(whole), x0, y0, width, height);
}

Lens OpenCvLens(const OpenCvDistortion& d) {
  Lens l;
  if (d.IsZero()) return l;
  l.model = LensModel::kOpenCv;
  l.c = {d.k1, d.k2, d.p1, d.p2, d.k3, 0, 0, 0, 0, 0};
  return l;
}

PinholeCamera::PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                             const OpenCvDistortion& distortion, const Eigen::Matrix3d& rotation,
                             const Eigen::Vector3d& center)
    : PinholeCamera(KeepRadius{}, kNaN, width, height, fx, fy, cx, cy, OpenCvLens(distortion), rotation, center) {}

PinholeCamera PinholeCamera::WithLens(int width, int height, double fx, double fy, double cx, double cy,
                                      const Lens& lens, const Eigen::Matrix3d& rotation,
                                      const Eigen::Vector3d& center) {
  return PinholeCamera(KeepRadius{}, kNaN, width, height, fx, fy, cx, cy, lens, rotation, center);
}

PinholeCamera::PinholeCamera(KeepRadius, double radius, int width, int height, double fx, double fy, double cx,
                             double cy, const Lens& lens, const Eigen::Matrix3d& rotation,
                             const Eigen::Vector3d& center)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), lens_(lens),
      rotation_(rotation), center_(center) {
  CheckIntrinsics();
  if (lens_.IsNone()) lens_ = Lens();
  opencv_ = lens_.model == LensModel::kNone || (lens_.model == LensModel::kOpenCv && lens_.IsOpenCv());
  if (opencv_ && lens_.model == LensModel::kOpenCv)
    opencv_coefficients_ = {lens_.c[0], lens_.c[1], lens_.c[2], lens_.c[3], lens_.c[4]};
  valid_radius_ = std::isnan(radius) ? FindValidRadius() : radius;
}

void PinholeCamera::CheckIntrinsics() const {
  DIMKIT_REQUIRE(width_ > 0 && height_ > 0, "pinhole camera: size must be positive, got ", width_, "x", height_);
  DIMKIT_REQUIRE(fx_ > 0 && fy_ > 0 && std::isfinite(fx_) && std::isfinite(fy_),
                 "pinhole camera: fx, fy must be positive and finite, got ", fx_, ", ", fy_);
  // Beyond 1e9 px (a field of view of a microradian per thousand pixels) every ray is the axis:
  // depth maps of such a camera are constant, "valid" nonsense.
  DIMKIT_REQUIRE(fx_ < 1e9 && fy_ < 1e9, "pinhole camera: fx, fy of ", fx_, ", ", fy_,
                 " px are not a camera's (at most 1e9 px)");
  DIMKIT_REQUIRE(std::isfinite(cx_) && std::isfinite(cy_), "pinhole camera: cx, cy must be finite, got ", cx_, ", ",
                 cy_);
  DIMKIT_REQUIRE(lens_.AllFinite(), "pinhole camera: the ", LensModelName(lens_.model),
                 " lens has a NaN or infinite coefficient");
}

namespace {
// Pixel of the normalised ray (a, b), any scalar.
template <typename T>
bool LensPixel(const Lens& lens, const double* k, const T& a, const T& b, T* u, T* v) {
  return lens_impl::LensProject(lens, k, a, b, u, v);
}
}  // namespace

double PinholeCamera::FindValidRadius() const {
  if (lens_.model == LensModel::kNone) return std::numeric_limits<double>::infinity();
  // March out along 64 rays from the optical axis, 0.25 degree at a time up to 89.5 degrees,
  // until the Jacobian of ray -> pixel changes sign (the lens folds) or the lens fails.
  using J = ceres::Jet<double, 2>;
  const double k[4] = {fx_, fy_, cx_, cy_};
  auto det_at = [&](double a, double b) {
    J u, v;
    if (!LensPixel(lens_, k, J(a, 0), J(b, 1), &u, &v)) return kNaN;
    return u.v[0] * v.v[1] - u.v[1] * v.v[0];
  };
  const double det0 = det_at(0, 0);
  if (!(std::isfinite(det0) && det0 != 0)) return 0;
  double radius = std::numeric_limits<double>::infinity();
  constexpr int kDirections = 64;
  constexpr double kStep = 0.25 * M_PI / 180, kLast = 89.5 * M_PI / 180;
  for (int d = 0; d < kDirections; ++d) {
    const double phi = 2 * M_PI * d / kDirections, ca = std::cos(phi), sa = std::sin(phi);
    double good = 0;
    for (double th = kStep; th <= kLast; th += kStep) {
      const double r = std::tan(th);
      if (r >= radius) break;
      const double det = det_at(r * ca, r * sa);
      if (!(std::isfinite(det) && det * det0 > 0)) {
        radius = std::min(radius, good);
        break;
      }
      good = r;
    }
  }
  return radius;
}

OpenCvDistortion PinholeCamera::distortion() const { return opencv_coefficients_; }

PinholeCamera PinholeCamera::Cropped(int x0, int y0, int width, int height) const {
  return PinholeCamera(KeepRadius{}, valid_radius_, width, height, fx_, fy_, cx_ - x0, cy_ - y0,
                       lens_.Cropped(x0, y0), rotation_, center_);
}

PinholeCamera PinholeCamera::Scaled(int s, int width, int height) const {
  return PinholeCamera(KeepRadius{}, valid_radius_, width, height, fx_ / s, fy_ / s, (cx_ + 0.5) / s - 0.5,
                       (cy_ + 0.5) / s - 0.5, lens_.Scaled(s), rotation_, center_);
}

PinholeCamera PinholeCamera::WithPose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& center) const {
  return PinholeCamera(KeepRadius{}, valid_radius_, width_, height_, fx_, fy_, cx_, cy_, lens_, rotation, center);
}

Eigen::Vector2d PinholeCamera::Distort(const Eigen::Vector2d& ab) const {
  const double a = ab.x(), b = ab.y();
  if (opencv_) {
    double ad = 0, bd = 0;
    OpenCvDistort(OpenCvArray(opencv_coefficients_), a, b, &ad, &bd);
    return {ad, bd};
  }
  const double k[4] = {fx_, fy_, cx_, cy_};
  double u, v;
  if (!LensPixel(lens_, k, a, b, &u, &v)) return {kNaN, kNaN};
  return {(u - cx_) / fx_, (v - cy_) / fy_};
}

Eigen::Vector2d PinholeCamera::Undistort(const Eigen::Vector2d& target) const {
  if (lens_.model == LensModel::kNone) return target;
  Eigen::Vector2d ab = target;
  if (opencv_) {
    const std::array<double, 8> c = OpenCvArray(opencv_coefficients_);
    // Newton on F(a, b) = Distort(a, b) - target with the analytic Jacobian: quadratic
    // convergence, so Unproject(Project(X)) == X to rounding, unlike OpenCV's fixed-point loop.
    for (int it = 0; it < 50; ++it) {
      const Eigen::Vector2d f = Distort(ab) - target;
      const Eigen::Matrix2d J = OpenCvJacobian(c, ab.x(), ab.y());
      const Eigen::Vector2d step = J.lu().solve(f);
      ab -= step;
      if (step.squaredNorm() < 1e-30) break;
    }
  } else if (lens_.model == LensModel::kMicmac && lens_.inverse) {
    // Under C2M the stored chain maps the image to the ideal pixel: no iteration.
    double x = (fx_ * target.x() + cx_) * lens_.frame_scale + lens_.frame_x;
    double y = (fy_ * target.y() + cy_) * lens_.frame_scale + lens_.frame_y;
    if (lens_.has_affine) {
      const auto& m = lens_.affine;
      const double det = m[1] * m[5] - m[2] * m[4], rx = x - m[0], ry = y - m[3];
      x = (m[5] * rx - m[2] * ry) / det;
      y = (-m[4] * rx + m[1] * ry) / det;
    }
    double ix, iy;
    lens_impl::MicmacChain(lens_, x, y, &ix, &iy);
    ab = {((ix - lens_.frame_x) / lens_.frame_scale - cx_) / fx_, ((iy - lens_.frame_y) / lens_.frame_scale - cy_) / fy_};
  } else {
    const double k[4] = {fx_, fy_, cx_, cy_};
    auto f = [&](const auto& a, const auto& b, auto* u, auto* v) {
      LensPixel(lens_, k, a, b, u, v);
      *u = (*u - cx_) / fx_;
      *v = (*v - cy_) / fy_;
    };
    double a = target.x(), b = target.y();
    if (!lens_impl::SolveNewton2(f, target.x(), target.y(), &a, &b)) return {kNaN, kNaN};
    ab = {a, b};
  }
  if (!(ab.squaredNorm() <= valid_radius_ * valid_radius_)) return {kNaN, kNaN};
  return ab;
}

std::string PinholeCamera::LensProblem() const {
  if (lens_.model == LensModel::kNone) return "";
  if (!(valid_radius_ > 0)) return "the lens does not map rays to pixels one-to-one even at the principal point";
  // A 33 x 33 grid and every 8th pixel of the border (at most 512 a side: a camera file may claim
  // a 500 000 px side, and fuzzing found the check taking seconds on one), pixel centres and the
  // image's outer corners.
  std::vector<Eigen::Vector2d> pixels;
  const double w = width_ - 1, h = height_ - 1;
  for (int j = 0; j <= 32; ++j)
    for (int i = 0; i <= 32; ++i) pixels.emplace_back(w * i / 32.0, h * j / 32.0);
  const double sx = std::max(8.0, width_ / 512.0), sy = std::max(8.0, height_ / 512.0);
  for (double x = 0; x < width_; x += sx) pixels.emplace_back(x, -0.5), pixels.emplace_back(x, h + 0.5);
  for (double y = 0; y < height_; y += sy) pixels.emplace_back(-0.5, y), pixels.emplace_back(w + 0.5, y);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w + 0.5, -0.5),
                                   Eigen::Vector2d(-0.5, h + 0.5), Eigen::Vector2d(w + 0.5, h + 0.5)})
    pixels.push_back(p);
  double worst = 0;
  Eigen::Vector2d at(0, 0);
  for (const Eigen::Vector2d& p : pixels) {
    const Eigen::Vector2d ab = Undistort({(p.x() - cx_) / fx_, (p.y() - cy_) / fy_});
    if (!ab.allFinite())
      return StrCat("the lens has no ray for pixel (", p.x(), ", ", p.y(), ") within the radius where it is one-to-one (",
                    valid_radius_, " in x/z, y/z): it is not invertible over the ", width_, " x ", height_, " image");
    const Eigen::Vector2d back = Distort(ab);
    const double e = std::hypot((back.x() * fx_ + cx_) - p.x(), (back.y() * fy_ + cy_) - p.y());
    if (!(e <= worst)) worst = e, at = p;
  }
  if (!(worst <= 1e-6))
    return StrCat("the lens inverts only to ", worst, " px at pixel (", at.x(), ", ", at.y(), ") (1e-6 px needed)");
  return "";
}

bool PinholeCamera::Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvd) const {
  const Eigen::Vector3d x = rotation_ * (X - center_);
  if (!(x.z() > 0)) return false;
  const double a = x.x() / x.z(), b = x.y() / x.z();
  if (!(a * a + b * b <= valid_radius_ * valid_radius_)) return false;
  if (opencv_) {
    const Eigen::Vector2d ab = Distort({a, b});
    *uvd = {fx_ * ab.x() + cx_, fy_ * ab.y() + cy_, x.z()};
    return true;
  }
  const double k[4] = {fx_, fy_, cx_, cy_};
  double u, v;
  if (!LensPixel(lens_, k, a, b, &u, &v)) return false;
  *uvd = {u, v, x.z()};
  return true;
}

Eigen::Vector3d PinholeCamera::Unproject(double u, double v, double depth) const {
  const Eigen::Vector2d ab = Undistort({(u - cx_) / fx_, (v - cy_) / fy_});
  return rotation_.transpose() * Eigen::Vector3d(ab.x() * depth, ab.y() * depth, depth) +
         center_;
}

void PinholeCamera::ProjectBatch(const double* xyz, size_t n, double* uvd) const {
  auto body = [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      Eigen::Vector3d out;
      if (Project(Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), &out)) {
        uvd[3 * i] = out.x(); uvd[3 * i + 1] = out.y(); uvd[3 * i + 2] = out.z();
      } else {
        uvd[3 * i] = uvd[3 * i + 1] = uvd[3 * i + 2] = kNaN;
      }
    }
  };
  if (n < kParallelGrain) {
    body(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kParallelGrain),
                    [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); });
}

}  // namespace dimkit
