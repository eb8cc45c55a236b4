// Late fusion, the "multi-view stereo" baseline the MV-DeepSimNets paper compares against:
// two-view depth maps of the reference with each query (rectified pair, MatchStereo, mapped
// back to the reference's native geometry), fused per pixel (the median of the depths that
// agree within a tolerance, else none). Early fusion (MatchMultiView) averages similarities
// before SGM instead.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/raster.h"
#include "matching/options.h"
#include "matching/pyramid.h"

namespace dimkit::matching {

struct PairDepthInfo {
  int dmin = 0, dmax = 0;  // disparity range searched
  bool mirrored = false;   // the reference was the right image: both were mirrored
  int64_t valid = 0;       // reference pixels with a depth
  nlohmann::json ToJson() const;
};

// Depth of the reference (native geometry, z along its axis) from the rectified pair with one
// query, over depths [zmin, zmax]. Both cameras must be pinholes of the same size (InputError
// naming `pair` otherwise). The disparity range covers [zmin, zmax] widened by 10 % and 2 px.
DepthMap PairwiseDepth(const View& reference, const View& query, double zmin, double zmax,
                       const MatchOptions& options, const SimilarityFactory& factory,
                       const std::string& pair, PairDepthInfo* info = nullptr);

struct FuseOptions {
  double tolerance = 0.01;  // relative: depths within tolerance x median agree
  int min_agree = 2;        // depths that must agree (capped by the number of maps)
  void Check() const;
};

struct FuseStats {
  int64_t fused = 0, disagreed = 0, unseen = 0;  // pixels with a value / without agreement / no map
};

// Per pixel: the median m of the maps' valid depths, the depths within tolerance x m of it, and
// their median when there are at least min(min_agree, maps) of them; NaN otherwise.
DepthMap FuseDepths(const std::vector<const DepthMap*>& maps, const FuseOptions& options,
                    FuseStats* stats = nullptr);

}  // namespace dimkit::matching
