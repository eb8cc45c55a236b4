// Stage 3: one point per pixel, the closest to the camera; near depth discontinuities only
// points of the front surface survive.
#pragma once

#include <cstdint>
#include <vector>

#include "core/raster.h"
#include "gt/gt_options.h"
#include "gt/reproject.h"

namespace dimkit::gt {

// The selection over the image extended by `margin` pixels on every side: pixel (u, v) of the
// image is raster pixel (u + margin, v + margin). Densification triangulates the margin's points
// too, so that triangles reach the image border; the GT written is the image part (Cropped()).
struct SparseDepth {
  DepthMap value;                  // the selected point's value (depth or height); NaN = none
  Raster<int32_t> index;           // the selected point's index in ProjectedPoints, -1 = none
  int margin = 0;
  uint64_t candidates = 0, selected = 0, behind_front = 0;  // inside the image

  int ImageWidth() const { return value.Width() - 2 * margin; }
  int ImageHeight() const { return value.Height() - 2 * margin; }
  int32_t IndexAt(int u, int v) const { return index.At(u + margin, v + margin); }
  DepthMap Cropped() const;  // the image part of `value`
};

// `pixel_angle` = radians per pixel (1 / f for a pinhole), used to allow the depth slope of
// tilted surfaces. Ordering is by range (distance along the line of sight). Points farther than
// `margin` pixels outside the image only serve the visibility neighbourhoods.
SparseDepth SelectClosest(const ProjectedPoints& points, const std::vector<uint8_t>& keep,
                          int width, int height, double pixel_angle,
                          const SelectionOptions& options, int margin = 0);

// The same, serially and plainly (one pass over the points, one over the pixels): the
// reference the parallel version is tested against.
SparseDepth SelectClosestReference(const ProjectedPoints& points, const std::vector<uint8_t>& keep,
                                   int width, int height, double pixel_angle,
                                   const SelectionOptions& options, int margin = 0);

}  // namespace dimkit::gt
