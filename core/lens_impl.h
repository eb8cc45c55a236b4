// The lens formulas of core/lens.h, templated on the scalar so that the same code serves plain
// projection (double), Newton's Jacobian and Ceres' automatic derivatives (ceres::Jet).
// Include only from .cc files that need them (core/camera.cc, gt/coregister.cc).
#pragma once

#include <cmath>
#include <limits>

#include <ceres/jet.h>

#include "core/lens.h"
#include "core/opencv_lens.h"

namespace dimkit::lens_impl {

inline double Value(double x) { return x; }
template <int N>
double Value(const ceres::Jet<double, N>& x) { return x.a; }

// Normalised models: (a, b) -> (a', b').
template <typename T>
void DistortNormalised(const Lens& lens, const T& a, const T& b, T* ad, T* bd) {
  using std::atan;
  using std::sqrt;
  using std::tan;
  const auto& c = lens.c;
  switch (lens.model) {
    case LensModel::kNone:
    case LensModel::kMicmac:
      *ad = a, *bd = b;
      return;
    case LensModel::kOpenCv:
      OpenCvDistort(c, a, b, ad, bd);
      return;
    case LensModel::kOpenCvFisheye: {
      const T r2 = a * a + b * b;
      if (Value(r2) < 1e-30) { *ad = a, *bd = b; return; }
      const T r = sqrt(r2);
      const T th = atan(r), th2 = th * th;
      const T thd = th * (T(1) + th2 * (c[0] + th2 * (c[1] + th2 * (c[2] + th2 * c[3]))));
      *ad = a * thd / r, *bd = b * thd / r;
      return;
    }
    case LensModel::kFov: {
      // COLMAP's FOVCameraModel::Distortion, with its two series branches.
      const double omega = c[0], omega2 = omega * omega, eps = 1e-4;
      const T r2 = a * a + b * b;
      T factor;
      if (omega2 < eps) {
        factor = (omega2 * r2) / T(3) - T(omega2 / 12) + T(1);
      } else if (Value(r2) < eps) {
        const double t = std::tan(omega / 2);
        factor = (T(-2 * t) * (T(4 * t * t) * r2 - T(3))) / T(3 * omega);
      } else {
        const T r = sqrt(r2);
        factor = atan(r * T(2 * std::tan(omega / 2))) / (r * T(omega));
      }
      *ad = a * factor, *bd = b * factor;
      return;
    }
    case LensModel::kThinPrismFisheye: {
      const T r2 = a * a + b * b;
      T u = a, v = b;
      if (Value(r2) > 1e-30) {
        const T r = sqrt(r2);
        const T th = atan(r);
        u = th * a / r, v = th * b / r;
      }
      const T u2 = u * u, uv = u * v, v2 = v * v, s2 = u2 + v2;
      const T radial = s2 * (c[0] + s2 * (c[1] + s2 * (c[4] + s2 * c[5])));
      *ad = u + u * radial + T(2) * c[2] * uv + c[3] * (s2 + T(2) * u2) + c[6] * s2;
      *bd = v + v * radial + T(2) * c[3] * uv + c[2] * (s2 + T(2) * v2) + c[7] * s2;
      return;
    }
    case LensModel::kMetashape: {
      const T r2 = a * a + b * b;
      const T radial = T(1) + r2 * (c[0] + r2 * (c[1] + r2 * (c[2] + r2 * c[3])));
      const T tang = T(1) + r2 * (c[6] + r2 * c[7]);
      const T x = a * radial + (c[4] * (r2 + T(2) * a * a) + T(2) * c[5] * a * b) * tang;
      const T y = b * radial + (c[5] * (r2 + T(2) * b * b) + T(2) * c[4] * a * b) * tang;
      *ad = x * (T(1) + c[8]) + y * c[9];
      *bd = y;
      return;
    }
  }
}

// One MicMac term, MicMac pixels in and out.
template <typename T>
void ApplyMicmacTerm(const MicmacTerm& t, const T& x, const T& y, T* xo, T* yo) {
  using std::sqrt;
  const auto& V = t.k;
  switch (t.kind) {
    case MicmacTerm::Kind::kRadial:
    case MicmacTerm::Kind::kFraser: {
      const T dx = x - t.cx, dy = y - t.cy;
      const T r2 = dx * dx + dy * dy;
      T factor(0);
      if (Value(r2) > t.rmax * t.rmax) {
        // ElDistRadiale_PolynImpair::DistDirecteR2 beyond RMax: the displacement continues with
        // its value and slope at RMax.
        double val = 0, diff = 0, rp = t.rmax;
        for (size_t i = 0; i < V.size(); ++i) {
          rp *= t.rmax * t.rmax;                              // rmax^(2i+3)
          val += V[i] * rp;                                  // k_i rmax^(2i+3)
          diff += V[i] * rp / t.rmax * double(2 * i + 3);    // d/dr of the above
        }
        const T r = sqrt(r2);
        factor = (T(val) + T(diff) * (r - T(t.rmax))) / r;
      } else {
        T rn(1);
        for (size_t i = 0; i < V.size(); ++i) {
          rn = rn * r2;
          factor = factor + V[i] * rn;
        }
      }
      *xo = x + dx * factor;
      *yo = y + dy * factor;
      if (t.kind == MicmacTerm::Kind::kFraser) {
        *xo += (T(2) * dx * dx + r2) * t.p1 + T(2) * dx * dy * t.p2 + t.b1 * dx + t.b2 * dy;
        *yo += (T(2) * dy * dy + r2) * t.p2 + T(2) * dx * dy * t.p1;
      }
      return;
    }
    case MicmacTerm::Kind::kEbner: {
      // cEbnersModel_Generator::DistElem, V[1..12] of Ebner's article = k[0..11].
      const double B2N = t.state * t.state * (2.0 / 3.0);
      const T xy = x * y, x2n = x * x - B2N, y2n = y * y - B2N;
      auto v = [&](int i) { return V[size_t(i - 1)]; };
      *xo = (1 + v(1)) * x + v(2) * y - v(3) * T(2) * x2n + v(4) * xy + v(5) * y2n + v(7) * x * y2n +
            v(9) * y * x2n + v(11) * x2n * y2n;
      *yo = (1 - v(1)) * y + v(2) * x + v(3) * xy - v(4) * T(2) * y2n + v(6) * x2n + v(8) * y * x2n +
            v(10) * x * y2n + v(12) * x2n * y2n;
      return;
    }
    case MicmacTerm::Kind::kDcBrown: {
      // cDCBrownModel_Generator::DistElem, V[1..14] = k[0..13], F its state.
      const double F = t.state;
      const T xy = x * y, x2 = x * x, y2 = y * y, xy2 = x * y2, x2y = x2 * y, x2y2 = x2 * y2, s = x2 + y2;
      auto v = [&](int i) { return V[size_t(i - 1)]; };
      *xo = (1 + v(1)) * x + v(2) * y + v(3) * xy + v(4) * y2 + v(5) * x2y + v(6) * xy2 + v(7) * x2y2 +
            v(13) * (x / F) * x2y2 + v(14) * x * s;
      *yo = y + v(8) * xy + v(9) * x2 + v(10) * x2y + v(11) * xy2 + v(12) * x2y2 + v(13) * (y / F) * x2y2 +
            v(14) * y * s;
      return;
    }
  }
}

// The stored chain in its own direction (ideal -> image under M2C, image -> ideal under C2M).
template <typename T>
void MicmacChain(const Lens& lens, T x, T y, T* xo, T* yo) {
  for (const MicmacTerm& t : lens.terms) {
    T nx, ny;
    ApplyMicmacTerm(t, x, y, &nx, &ny);
    x = nx, y = ny;
  }
  *xo = x, *yo = y;
}

// Solves F(x) = target by Newton from x0 with F's Jacobian from Jets; false when it does not
// converge (a fold, or a target outside F's image). F(x, y, &xo, &yo) is a generic callable.
template <typename F>
bool SolveNewton2(const F& f, double tx, double ty, double* x, double* y, int max_iterations = 60) {
  using J = ceres::Jet<double, 2>;
  double bx = *x, by = *y;
  for (int it = 0; it < max_iterations; ++it) {
    J jx(bx, 0), jy(by, 1), ox, oy;
    f(jx, jy, &ox, &oy);
    const double fx = ox.a - tx, fy = oy.a - ty;
    const double a = ox.v[0], b = ox.v[1], c = oy.v[0], d = oy.v[1];
    const double det = a * d - b * c;
    if (!std::isfinite(det) || std::fabs(det) < 1e-300) return false;
    const double sx = (d * fx - b * fy) / det, sy = (-c * fx + a * fy) / det;
    bx -= sx, by -= sy;
    if (!std::isfinite(bx) || !std::isfinite(by)) return false;
    if (sx * sx + sy * sy <= 1e-28 * (1 + bx * bx + by * by)) {
      *x = bx, *y = by;
      return true;
    }
  }
  *x = bx, *y = by;
  return false;
}

// The ideal MicMac pixel -> the image's, in MicMac pixels (the chain, inverted under C2M, then
// the affine).
template <typename T>
bool MicmacIdealToImage(const Lens& lens, const T& x, const T& y, T* xo, T* yo) {
  T ix, iy;
  if (!lens.inverse) {
    MicmacChain(lens, x, y, &ix, &iy);
  } else {
    // Solve chain(p) = (x, y) in doubles, then one Newton step in T carries the derivatives.
    double px = Value(x), py = Value(y);
    auto chain = [&](const auto& u, const auto& v, auto* uo, auto* vo) { MicmacChain(lens, u, v, uo, vo); };
    if (!SolveNewton2(chain, Value(x), Value(y), &px, &py)) return false;
    using J = ceres::Jet<double, 2>;
    J jx(px, 0), jy(py, 1), ox, oy;
    MicmacChain(lens, jx, jy, &ox, &oy);
    const double a = ox.v[0], b = ox.v[1], c = oy.v[0], d = oy.v[1], det = a * d - b * c;
    const T rx = x - ox.a, ry = y - oy.a;
    ix = T(px) + (d * rx - b * ry) / det;
    iy = T(py) + (-c * rx + a * ry) / det;
  }
  if (lens.has_affine) {
    const auto& m = lens.affine;
    *xo = m[0] + m[1] * ix + m[2] * iy;
    *yo = m[3] + m[4] * ix + m[5] * iy;
  } else {
    *xo = ix, *yo = iy;
  }
  return true;
}

// Normalised ray (a, b) -> pixel (u, v) of a camera with intrinsics K = {fx, fy, cx, cy}.
template <typename T, typename K>
bool LensProject(const Lens& lens, const K* k, const T& a, const T& b, T* u, T* v) {
  if (lens.model != LensModel::kMicmac) {
    T ad, bd;
    DistortNormalised(lens, a, b, &ad, &bd);
    *u = k[0] * ad + k[2];
    *v = k[1] * bd + k[3];
    return true;
  }
  const double s = lens.frame_scale;
  const T x = (k[0] * a + k[2]) * s + lens.frame_x, y = (k[1] * b + k[3]) * s + lens.frame_y;
  T xo, yo;
  if (!MicmacIdealToImage(lens, x, y, &xo, &yo)) return false;
  *u = (xo - lens.frame_x) / s;
  *v = (yo - lens.frame_y) / s;
  return true;
}

}  // namespace dimkit::lens_impl
