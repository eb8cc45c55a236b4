// Multi-view geometric consistency: a reference depth (or height) survives where it agrees with
// the queries' own depth maps. The reference pixel p with value z is lifted to X, projected into
// the query, the query's value there (nearest pixel) is lifted back to X' and projected into the
// reference: p' must lie within max_reprojection_px of p and its value within
// max_relative_value of z (depths; heights compare in metres with max_height_m).
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/raster.h"

namespace dimkit::matching {

struct ConsistencyOptions {
  double max_reprojection_px = 1.0;
  double max_relative_value = 0.01;  // pinhole: |z' - z| / z
  double max_height_m = 0.5;         // RPC: |h' - h|
  int min_agreeing = 1;              // queries that must agree
  void Check() const;
};

struct ConsistencyView {
  const DepthMap* value;  // the query's depth / height map, in its own geometry
  const Camera* camera;
};

struct ConsistencyStats {
  int64_t checked = 0, kept = 0, removed = 0;
};

// Sets to NaN the pixels of `value` that fewer than min_agreeing views confirm.
ConsistencyStats FilterByConsistency(DepthMap* value, const Camera& camera,
                                     const std::vector<ConsistencyView>& views,
                                     const ConsistencyOptions& options);

}  // namespace dimkit::matching
