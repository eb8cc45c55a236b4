// Rendering of a synthetic view: image (8-bit grey) and exact depth truth.
#pragma once

#include <cstdint>
#include <functional>

#include "core/camera.h"
#include "core/raster.h"
#include "sim/city.h"

namespace dimkit::sim {

// Albedo in [0, 1] of a surface point: procedural, deterministic, a function of position only
// (so every view sees the same texture, as matching requires).
double Albedo(const CityModel& city, const Primitive& p, const Eigen::Vector3d& point,
              const Eigen::Vector3d& normal, uint64_t seed);

struct RenderedView {
  Image8 image;
  DepthMap depth;                 // z along the optical axis, metres; NaN where nothing is hit
  Raster<int32_t> primitive;      // primitive seen at each pixel centre, -1 none
  Raster<uint8_t> face;           // 1 = roof or ground-like (normal up), 2 = wall-like
  Image16 image16;                // options.bits > 8: the same rendering in dark_dn..bright_dn
};

// `camera` must be in the city's local frame. Deterministic for (seed, view).
RenderedView RenderView(const CityModel& city, const PinholeCamera& camera,
                        const RenderSynthOptions& options, uint64_t seed, int view);

// Any sensor: ray(u, v, &origin, &unit_dir) in the local frame. The truth value is the depth
// along `view_dir` (pinhole) or, with value_is_height, the height of the hit (RPC images).
using RayFunction = std::function<void(double, double, Eigen::Vector3d*, Eigen::Vector3d*)>;
RenderedView RenderRays(const CityModel& city, int width, int height, const RayFunction& ray,
                        bool value_is_height, const Eigen::Vector3d& view_dir,
                        const RenderSynthOptions& options, uint64_t seed, int view);

// Unit direction of the ray through pixel (u, v) of a pinhole camera (distortion included).
Eigen::Vector3d PixelRay(const PinholeCamera& camera, double u, double v);

}  // namespace dimkit::sim
