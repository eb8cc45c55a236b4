// A pushbroom-like satellite sensor for synthetic scenes, and the RPC00B fitted to it.
//
// The sensor moves along a straight track; image line v is taken from C(v) = c0 + v * step * along,
// and column u looks along R * ((u - cx) / f, 0, 1) (sensor x across track, z the look direction,
// tilted fore or aft by the view's pitch). With a constant attitude every line's rays lie in a
// plane of fixed normal, so ground -> image is closed form: no iteration, exact truth.
#pragma once

#include <string>

#include <Eigen/Core>

#include "core/camera.h"

namespace dimkit::sim {

struct PushbroomSensor {
  int width = 0, height = 0;
  double f = 0, cx = 0;            // pixels
  Eigen::Vector3d c0;              // position for line 0 (local metres)
  Eigen::Vector3d along;           // unit flight direction
  double step = 0;                 // metres flown per line
  Eigen::Matrix3d R;               // sensor -> local rotation (columns: across, scan-plane normal, look)

  // Ray of pixel (u, v): origin and unit direction (local frame).
  void Ray(double u, double v, Eigen::Vector3d* origin, Eigen::Vector3d* dir) const;
  // Ground (local) -> (u, v); false behind the sensor.
  bool Project(const Eigen::Vector3d& X, double* u, double* v) const;
};

// Sensor at `altitude` above `ground_z`, imaging the rectangle centred at `centre` with ground
// resolution `gsd`, looking fore / aft by `pitch_rad` (the along-track stereo angle).
PushbroomSensor MakePushbroom(int width, int height, double gsd, double altitude, double ground_z,
                              const Eigen::Vector2d& centre, double pitch_rad);

// RPC00B of the sensor by least squares on a 3-D grid of ground points over the image and the
// height range [h_min, h_max] (terrain-independent), in dimkit's pixel convention as RpcCamera
// reads it. World = local + origin in `crs`. *residual_px = largest error on a denser check
// grid.
RpcCoefficients FitRpc(const PushbroomSensor& sensor, const Eigen::Vector3d& origin,
                       const std::string& crs, double h_min, double h_max, double* residual_px);

}  // namespace dimkit::sim
