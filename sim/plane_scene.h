// Exact planar scenes for matching tests and benchmarks: a textured horizontal plane seen by
// pinhole cameras (with distortion) or by pushbroom sensors through fitted RPCs. Every depth is
// known in closed form, so a matcher's error on them is its own.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/raster.h"

namespace dimkit::sim {

// Band-limited texture of the ground: hashed values on a lattice of `cell` metres, bilinear.
inline double Texture(double x, double y, double cell) {
  auto h = [](int64_t i, int64_t j) {
    uint64_t z = uint64_t(i) * 0x9E3779B97F4A7C15ull ^ uint64_t(j) * 0xC2B2AE3D27D4EB4Full;
    z = (z ^ (z >> 31)) * 0xBF58476D1CE4E5B9ull;
    return double((z ^ (z >> 29)) & 0xFFFF) / 65535.0;
  };
  const double gx = x / cell, gy = y / cell;
  const int64_t i = int64_t(std::floor(gx)), j = int64_t(std::floor(gy));
  const double fx = gx - i, fy = gy - j;
  return (1 - fy) * ((1 - fx) * h(i, j) + fx * h(i + 1, j)) + fy * ((1 - fx) * h(i, j + 1) + fx * h(i + 1, j + 1));
}

// Image of the plane z = plane_z through ray(u, v) (origin, unit direction), supersampled
// `ss` x `ss` per pixel (odd).
template <typename RayFn>
RasterF RenderPlane(int w, int h, double plane_z, double cell, RayFn ray, int ss = 3) {
  RasterF im(w, h);
  const int half = ss / 2;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      double s = 0;
      for (int a = -half; a <= half; ++a)
        for (int b = -half; b <= half; ++b) {
          Eigen::Vector3d o, d;
          ray(u + double(a) / ss, v + double(b) / ss, &o, &d);
          const Eigen::Vector3d X = o + d * ((plane_z - o.z()) / d.z());
          s += Texture(X.x(), X.y(), cell);
        }
      im.At(u, v) = float(20 + 215 * s / (ss * ss));
    }
  return im;
}

// Nadir pinhole at (cx_world, 0, height) over the plane z = 0, with barrel distortion.
inline PinholeCamera NadirPinhole(int w, int h, double f, double x, double height, double k1) {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // camera x = east, y = south, z = down
  OpenCvDistortion dist;
  dist.k1 = k1;
  dist.k2 = 0.2 * k1 * k1;
  return PinholeCamera(w, h, f, f, (w - 1) / 2.0, (h - 1) / 2.0, dist, R, Eigen::Vector3d(x, 0, height));
}

inline RasterF RenderPinholePlane(const PinholeCamera& cam, double cell, int ss = 3) {
  return RenderPlane(cam.Width(), cam.Height(), 0.0, cell, [&](double u, double v, Eigen::Vector3d* o, Eigen::Vector3d* d) {
    *o = cam.center();
    *d = (cam.Unproject(u, v, 1.0) - cam.center()).normalized();
  }, ss);
}

}  // namespace dimkit::sim
