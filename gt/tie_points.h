// SIFT tie points between images, chained into tracks: what co-registration adjusts on besides
// GCPs (pinhole bundle adjustment and the RPC bias solve alike).
#pragma once

#include <cstddef>
#include <vector>

#include "core/raster.h"

namespace dimkit::gt {

struct TieObservation {
  size_t image;
  double u, v;
};
using Track = std::vector<TieObservation>;

struct TieTrackOptions {
  int features = 4000;        // SIFT features per image
  double ratio = 0.8;         // Lowe's ratio test, and mutual best matches
  double ransac_px = 1.0;     // RANSAC on the fundamental matrix of each pair: the epipolar model
                              // holds for pinhole pairs exactly and for RPC pairs over a crop
                              // (locally affine pushbroom geometry), a bias shift included
  int min_pair_matches = 16;  // fewer matches: the pair is not tied
};

// Pairwise matches of the images with use[i] set, chained by union-find into tracks seen at
// most once per image (a track seen twice in one image is ambiguous and dropped).
std::vector<Track> TieTracks(const std::vector<const Image8*>& images, const std::vector<bool>& use,
                             const TieTrackOptions& options);

}  // namespace dimkit::gt
