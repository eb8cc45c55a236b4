// The GT of one image: reprojection -> visibility (passes, walls) -> closest-to-camera selection ->
// densification.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/point_cloud.h"
#include "gt/densify.h"
#include "gt/gt_options.h"
#include "gt/reproject.h"
#include "gt/selection.h"
#include "gt/visibility.h"
#include "gt/walls.h"

namespace dimkit::gt {

struct ImageGt {
  ProjectedPoints points;
  ReprojectStats reproject;
  VisibilityResult visibility;  // keep: after the passes and the wall test
  WallStats walls;
  SparseDepth sparse;
  DenseDepth dense;
  double pixel_angle = 0;
  std::vector<std::string> warnings;
  nlohmann::json stats;  // counts per stage and pass, parameters, timings (visibility.json)
};

// Radians per pixel at the image centre (1 / f for pinhole images).
double PixelAngle(const Camera& camera);

ImageGt ComputeImageGt(PointStream* lidar, const Camera& camera, const GtOptions& options,
                       bool keep_xyz = false);

}  // namespace dimkit::gt
