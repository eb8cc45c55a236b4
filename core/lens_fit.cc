#include "core/lens_fit.h"

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "core/opencv_lens.h"

namespace dimkit {
namespace {
constexpr int kParams = 9;

OpenCvIntrinsics FromVector(const Eigen::Matrix<double, kParams, 1>& v) {
  OpenCvIntrinsics m;
  m.fx = v[0], m.fy = v[1], m.cx = v[2], m.cy = v[3];
  m.distortion = {v[4], v[5], v[6], v[7], v[8]};
  return m;
}
Eigen::Matrix<double, kParams, 1> ToVector(const OpenCvIntrinsics& m) {
  Eigen::Matrix<double, kParams, 1> v;
  v << m.fx, m.fy, m.cx, m.cy, m.distortion.k1, m.distortion.k2, m.distortion.p1, m.distortion.p2, m.distortion.k3;
  return v;
}
}  // namespace

Eigen::Vector2d OpenCvIntrinsics::Project(double a, double b) const {
  double ad = 0, bd = 0;
  OpenCvDistort(OpenCvArray(distortion), a, b, &ad, &bd);
  return {fx * ad + cx, fy * bd + cy};
}

LensFit FitLensModel(const std::function<Eigen::Vector2d(double a, double b)>& project, int width, int height,
                     const OpenCvIntrinsics& start) {
  // Rays through a grid of the image under the starting model (undistorted: the start is only
  // a guide for where the image is).
  std::vector<Eigen::Vector2d> rays, target;
  for (int j = 0; j <= 30; ++j)
    for (int i = 0; i <= 40; ++i) {
      const double u = (width - 1) * i / 40.0, v = (height - 1) * j / 30.0;
      const double a = (u - start.cx) / start.fx, b = (v - start.cy) / start.fy;
      rays.emplace_back(a, b);
      target.push_back(project(a, b));
    }
  const size_t n = rays.size();
  Eigen::Matrix<double, kParams, 1> x = ToVector(start);
  auto residuals = [&](const Eigen::Matrix<double, kParams, 1>& p) {
    const OpenCvIntrinsics m = FromVector(p);
    Eigen::VectorXd r(2 * n);
    for (size_t k = 0; k < n; ++k) r.segment<2>(2 * k) = m.Project(rays[k].x(), rays[k].y()) - target[k];
    return r;
  };
  Eigen::VectorXd r = residuals(x);
  double cost = r.squaredNorm(), lambda = 1e-3;
  for (int it = 0; it < 100 && cost > 0; ++it) {
    // Central differences with steps scaled to each parameter (focal ~1e3 px, k ~1e-1).
    Eigen::MatrixXd jac(2 * n, kParams);
    for (int p = 0; p < kParams; ++p) {
      const double h = p < 4 ? 1e-4 * std::max(1.0, std::abs(x[p])) : 1e-7;
      Eigen::Matrix<double, kParams, 1> xp = x, xm = x;
      xp[p] += h;
      xm[p] -= h;
      jac.col(p) = (residuals(xp) - residuals(xm)) / (2 * h);
    }
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jtr = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, kParams, 1> step = a.ldlt().solve(-jtr);
      const Eigen::VectorXd rn = residuals(x + step);
      if (rn.squaredNorm() < cost) {
        x += step;
        r = rn;
        const double previous = cost;
        cost = rn.squaredNorm();
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        if (previous - cost < 1e-14 * (1 + previous)) it = 100;  // converged
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  LensFit fit;
  fit.model = FromVector(x);
  fit.samples = int(n);
  double sum = 0;
  for (size_t k = 0; k < n; ++k) {
    const double e = r.segment<2>(2 * k).norm();
    fit.max_residual_px = std::max(fit.max_residual_px, e);
    sum += e * e;
  }
  fit.rms_residual_px = std::sqrt(sum / double(n));
  return fit;
}

}  // namespace dimkit
