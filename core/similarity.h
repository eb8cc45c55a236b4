// A similarity X' = s R X + t between two world frames (another tool's frame and the Lidar's),
// and what it does to a camera pose.
#pragma once

#include <Eigen/Core>

namespace dimkit {

struct Similarity {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d Apply(const Eigen::Vector3d& x) const { return scale * rotation * x + translation; }

  // A pose x_cam = R (X - C) in the source frame, moved to the target frame: x_cam' = R A^T
  // (X' - C') with C' = s A C + t, the same ray for every point (x_cam' = s x_cam), depths in the
  // target frame's units.
  Eigen::Matrix3d MoveRotation(const Eigen::Matrix3d& cam_from_world) const {
    return cam_from_world * rotation.transpose();
  }
  Eigen::Vector3d MoveCentre(const Eigen::Vector3d& centre) const { return Apply(centre); }
};

}  // namespace dimkit
