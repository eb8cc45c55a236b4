#include "core/camera.h"

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

#include "core/error.h"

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
    return std::make_unique<PinholeCamera>(width, height, p->fx(), p->fy(), p->cx() - x0, p->cy() - y0,
                                           p->distortion(), p->rotation(), p->center());
  return std::make_unique<WindowCamera>(std::move(whole), x0, y0, width, height);
}

PinholeCamera::PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                             const Distortion& distortion, const Eigen::Matrix3d& rotation,
                             const Eigen::Vector3d& center)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy),
      distortion_(distortion), rotation_(rotation), center_(center) {
  DIMKIT_REQUIRE(width > 0 && height > 0, "pinhole camera: size must be positive, got ", width,
                 "x", height);
  DIMKIT_REQUIRE(fx > 0 && fy > 0, "pinhole camera: fx, fy must be positive");
}

Eigen::Vector2d PinholeCamera::Distort(const Eigen::Vector2d& ab) const {
  const double a = ab.x(), b = ab.y();
  const Distortion& d = distortion_;
  const double r2 = a * a + b * b;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {a * radial + 2 * d.p1 * a * b + d.p2 * (r2 + 2 * a * a),
          b * radial + d.p1 * (r2 + 2 * b * b) + 2 * d.p2 * a * b};
}

Eigen::Vector2d PinholeCamera::Undistort(const Eigen::Vector2d& target) const {
  if (distortion_.IsZero()) return target;
  const Distortion& d = distortion_;
  Eigen::Vector2d ab = target;
  // Newton on F(a, b) = Distort(a, b) - target with the analytic Jacobian: quadratic
  // convergence, so Unproject(Project(X)) == X to rounding, unlike OpenCV's fixed-point loop.
  for (int it = 0; it < 50; ++it) {
    const double a = ab.x(), b = ab.y();
    const double r2 = a * a + b * b;
    const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double dradial_dr2 = d.k1 + r2 * (2 * d.k2 + 3 * d.k3 * r2);
    const Eigen::Vector2d f = Distort(ab) - target;
    Eigen::Matrix2d J;
    J(0, 0) = radial + a * dradial_dr2 * 2 * a + 2 * d.p1 * b + d.p2 * 6 * a;
    J(0, 1) = a * dradial_dr2 * 2 * b + 2 * d.p1 * a + d.p2 * 2 * b;
    J(1, 0) = b * dradial_dr2 * 2 * a + d.p1 * 2 * a + 2 * d.p2 * b;
    J(1, 1) = radial + b * dradial_dr2 * 2 * b + d.p1 * 6 * b + 2 * d.p2 * a;
    const Eigen::Vector2d step = J.lu().solve(f);
    ab -= step;
    if (step.squaredNorm() < 1e-30) break;
  }
  return ab;
}

bool PinholeCamera::Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvd) const {
  const Eigen::Vector3d x = rotation_ * (X - center_);
  if (!(x.z() > 0)) return false;
  const Eigen::Vector2d ab = Distort({x.x() / x.z(), x.y() / x.z()});
  *uvd = {fx_ * ab.x() + cx_, fy_ * ab.y() + cy_, x.z()};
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
