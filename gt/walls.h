// Stage 2b: points behind unsampled walls (2.5-D).
//
// Airborne Lidar samples roofs and ground, hardly facades, so a facade that faces the camera has
// no points in front of the ground it hides: Biasutti's score, which only compares a point with
// its image-plane neighbours, cannot remove that ground once the facade's image is wider than a
// neighbourhood (oblique views, tall buildings far from nadir). dimkit adds the 2.5-D assumption
// of airborne mapping: every roof-edge point stands on a vertical column down to the ground. A
// column's image runs from the point toward the image of its foot; along it, the column has a
// known height. A point whose pixel lies on a column's image where the column is higher than the
// point by more than gap_m is behind that wall (a line of sight descends: it met the column
// first). A point in front of the wall is not: there the column is below it.
//
// Column sources are edge points: not vegetation (LAS 3-5), with a drop of wall_min_height_m
// within 3 point spacings toward the foot, and supported by the same surface in at least two
// cells on the other side (so an isolated high outlier raises no wall).
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "gt/gt_options.h"
#include "gt/reproject.h"

namespace dimkit::gt {

struct WallStats {
  uint64_t edge_points = 0;  // columns raised
  uint64_t removed = 0;      // points found behind a wall
  double seconds = 0;
};

// Clears keep[i] for the kept points behind a wall. The wall image covers the image extended by
// `margin` pixels (as the selection). Camera calls run on one thread unless the camera is a
// pinhole (RPC transformers are not thread-safe).
WallStats RemoveBehindWalls(const ProjectedPoints& points, const Camera& camera, int width, int height,
                            int margin, const VisibilityOptions& options, std::vector<uint8_t>* keep);

}  // namespace dimkit::gt
