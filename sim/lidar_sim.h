// Simulated airborne Lidar: scanner positions along flight lines in x and in y, a line scanner
// sweeping +/- scan_angle across track, first-return ray casting against the city (tree crowns
// let some pulses through to the ground), Gaussian range noise along the beam, and a small share
// of isolated outliers classified as noise (LAS class 7).
#pragma once

#include <vector>

#include "core/point_cloud.h"
#include "sim/city.h"

namespace dimkit::sim {

struct SimulatedLidar {
  PointCloud cloud;                       // local coordinates (the caller adds the origin)
  // Per point: the noise-free surface point, the primitive hit and its normal; outliers have
  // primitive -1. Used to build the "surface seen by the Lidar" masks.
  std::vector<Eigen::Vector3d> true_points;
  std::vector<int> primitive;
  std::vector<Eigen::Vector3d> normals;
  size_t pulses = 0, outliers = 0;
};

// Pulses are kept where their nominal ground point falls in [lo, hi] (local x, y).
SimulatedLidar SimulateLidar(const CityModel& city, const SynthOptions& options,
                             const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);

}  // namespace dimkit::sim
