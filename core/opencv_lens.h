// OpenCV's lens model (radial k1, k2, k3, tangential p1, p2, and the rational k4..k6 of
// CALIB_RATIONAL_MODEL), written once: the value templated on the scalar (double for
// projection, ceres::Jet for co-registration's automatic derivatives), and its analytic
// Jacobian for Newton's undistortion. Used by core/lens_impl.h (every lens of a Lens),
// PinholeCamera's fast path and the lens fit (core/lens_fit.h). Coefficients in OpenCV's
// order: c = {k1, k2, p1, p2, k3, k4, k5, k6}.
#pragma once

#include <Eigen/Core>

namespace dimkit {

// Normalised (a, b) -> distorted (a', b').
template <typename T, typename C>
inline void OpenCvDistort(const C& c, const T& a, const T& b, T* ad, T* bd) {
  const T r2 = a * a + b * b;
  T radial = T(1) + r2 * (c[0] + r2 * (c[1] + r2 * c[4]));
  if (c[5] != 0 || c[6] != 0 || c[7] != 0) radial /= T(1) + r2 * (c[5] + r2 * (c[6] + r2 * c[7]));
  *ad = a * radial + T(2) * c[2] * a * b + c[3] * (r2 + T(2) * a * a);
  *bd = b * radial + c[2] * (r2 + T(2) * b * b) + T(2) * c[3] * a * b;
}

// d(a', b') / d(a, b) of the five-coefficient model (k4..k6 zero, as PinholeCamera's fast path
// holds only those).
template <typename C>
inline Eigen::Matrix2d OpenCvJacobian(const C& c, double a, double b) {
  const double k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3], k3 = c[4];
  const double r2 = a * a + b * b;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double dradial_dr2 = k1 + r2 * (2 * k2 + 3 * k3 * r2);
  Eigen::Matrix2d J;
  J(0, 0) = radial + a * dradial_dr2 * 2 * a + 2 * p1 * b + p2 * 6 * a;
  J(0, 1) = a * dradial_dr2 * 2 * b + 2 * p1 * a + p2 * 2 * b;
  J(1, 0) = b * dradial_dr2 * 2 * a + p1 * 2 * a + 2 * p2 * b;
  J(1, 1) = radial + b * dradial_dr2 * 2 * b + p1 * 6 * b + 2 * p2 * a;
  return J;
}

}  // namespace dimkit
