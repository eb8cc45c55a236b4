// Stage 4: dense GT by Delaunay triangulation (CGAL) of the selected points at their sub-pixel
// positions, rasterising each kept triangle (barycentric, inverse depth for pinhole images so
// planes stay planar, height for RPC images). Triangles are rejected when their longest edge
// exceeds max_edge_px, when an edge's depth change exceeds what a surface tilted by
// max_incidence could produce (a discontinuity: the triangle would bridge two surfaces), or when
// they are slivers.
#pragma once

#include <cstdint>

#include "core/raster.h"
#include "gt/gt_options.h"
#include "gt/reproject.h"
#include "gt/selection.h"

namespace dimkit::gt {

struct DenseDepth {
  DepthMap value;    // NaN = no value
  Raster<uint8_t> source;  // 1 = a Lidar point, 2 = interpolated, 0 = none
  // triangles: every finite Delaunay triangle; kept / rejected_*: of those holding a pixel
  // centre of the image (the others are never classified).
  uint64_t triangles = 0, kept_triangles = 0, rejected_long = 0, rejected_jump = 0,
           rejected_sliver = 0, lidar_pixels = 0, interpolated_pixels = 0;
  double max_edge_px = 0;  // the limit used
};

// value_is_height: interpolate linearly (RPC heights) instead of inverse depth.
DenseDepth Densify(const ProjectedPoints& points, const SparseDepth& sparse, double pixel_angle,
                   bool value_is_height, const DensifyOptions& options);

}  // namespace dimkit::gt
