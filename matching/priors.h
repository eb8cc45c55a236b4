// Geometry priors (MV-DeepSimNets): features learned on epipolar pairs are computed on each
// (reference, query) pair brought into an aligned geometry, then warped back to the native
// geometry, where the plane sweep compares them.
//   epipolar:   calibrated rectification of a pinhole pair (OpenCV stereoRectify, distortion
//               folded into the same maps), turned by 90 degrees when the baseline runs along
//               columns so that disparities run along rows;
//   homography: SIFT + ratio test + RANSAC homography query -> reference, the query warped into
//               the reference geometry, both turned by 90 degrees when the parallax runs along
//               columns (--rotate auto) or as asked; works for any camera model (RPC too).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/rectification.h"
#include "core/raster.h"
#include "matching/options.h"
#include "matching/similarity.h"

namespace dimkit::matching {

// AlignMaps (core/rectification.h): one image of a pair at one pyramid level.

class PairPrior {
 public:
  virtual ~PairPrior() = default;
  // Maps of the reference (reference = true) or the query at level scale s (pixel conventions of
  // ScaleCamera) for native images of size w x h.
  virtual AlignMaps Maps(int s, bool reference, int w, int h) const = 0;
  virtual nlohmann::json ToJson() const = 0;
};

// True when the parallax between the two views runs mostly along the reference's columns (the
// line of sight of the query through the reference's centre, projected into the reference).
bool ParallaxAlongColumns(const Camera& ref, const Camera& query, double value);

// InputError naming `pair` when the cameras are not both pinhole.
std::unique_ptr<PairPrior> MakeEpipolarPrior(const Camera& ref, const Camera& query, Rotate rotate,
                                             double value, const std::string& pair);
// InputError naming `pair` when RANSAC keeps fewer than min_inliers matches.
std::unique_ptr<PairPrior> MakeHomographyPrior(const Image8& ref_image, const Camera& ref,
                                               const Image8& query_image, const Camera& query,
                                               Rotate rotate, double value, const std::string& pair,
                                               int min_inliers = 30);

// The native image resampled into the aligned geometry (bilinear, border replicated).
RasterF ToAligned(const RasterF& native, const AlignMaps& maps);
// Aligned features brought back to the native geometry (bilinear; NaN where the native pixel
// has no aligned position).
PlanarImage FromAligned(const PlanarImage& aligned, const AlignMaps& maps);

}  // namespace dimkit::matching
