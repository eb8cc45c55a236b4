// Stage 3: one point per pixel, the closest to the camera; near depth discontinuities only
// points of the front surface survive.
#pragma once

#include <cstdint>
#include <vector>

#include "core/raster.h"
#include "gt/gt_options.h"
#include "gt/reproject.h"

namespace dimkit::gt {

struct SparseDepth {
  DepthMap value;                  // the selected point's value (depth or height); NaN = none
  Raster<int32_t> index;           // the selected point's index in ProjectedPoints, -1 = none
  uint64_t candidates = 0, selected = 0, behind_front = 0;
};

// `pixel_angle` = radians per pixel (1 / f for a pinhole), used to allow the depth slope of
// tilted surfaces. Ordering is by range (distance along the line of sight).
SparseDepth SelectClosest(const ProjectedPoints& points, const std::vector<uint8_t>& keep,
                          int width, int height, double pixel_angle,
                          const SelectionOptions& options);

}  // namespace dimkit::gt
