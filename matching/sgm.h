// Semi-global matching on an envelope cost volume (Hirschmueller 2008, with MicMac's per-pixel
// hypothesis ranges): 8 or 16 path directions, P1 / P2 in cost units, P2 optionally reduced
// across grey-level edges; then winner-take-all with parabola sub-pixel refinement, a
// uniqueness ratio, a confidence, and (rectified pairs) the right image's winners for the
// left-right check.
//
// Along a path, a hypothesis the previous pixel does not hold counts as min + P2 (reachable by a
// jump only), so paths cross envelope boundaries without bias towards either side.
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include "core/raster.h"
#include "matching/cost_volume.h"
#include "matching/options.h"

namespace dimkit::matching {

// The path directions (dx, dy): the first 8 are the usual ones, 16 adds the knight moves.
const std::vector<std::array<int, 2>>& SgmDirections(int paths);

// P2 between p - r and p along a path, quantised units: P2 / (1 + |dI| / gamma), at least P1
// (Hirschmueller's reduction across grey-level edges, where depth edges usually are).
inline int AdaptiveP2(int p1, int p2, float grey_p, float grey_prev, float inv_gamma) {
  const float g = grey_p > grey_prev ? grey_p - grey_prev : grey_prev - grey_p;
  return std::max(p1, static_cast<int>(float(p2) / (1.f + g * inv_gamma) + 0.5f));
}

// Sum over the paths of the path costs L_r (same envelope as `cost`). `guide` is the reference
// image (grey levels, for the adaptive P2); it may be null when options.adaptive_p2 is false.
CostVolume AggregateSgm(const CostVolume& cost, const RasterF* guide, const SgmOptions& options);

struct Winners {
  RasterF index;       // fractional hypothesis index, NaN = none (rejected by uniqueness)
  Raster<int32_t> best;  // integer winner, -1 = none
  RasterF confidence;  // (second-best minimum - best) / number of paths, cost units
};

// Winner-take-all on aggregated costs. `paths` is the number summed (to express the confidence
// per path).
Winners SelectWinners(const CostVolume& aggregated, int paths, const SgmOptions& options);

// Rectified pairs, hypothesis i = disparity first + i (level pixels): the winning index of every
// right-image pixel, from the same aggregated volume (right pixel x holds left pixel x + d);
// -1 where no left pixel offers it.
Raster<int32_t> RightWinners(const CostVolume& aggregated, int first_disparity);

// Invalidates left winners whose right winner disagrees by more than `tolerance` hypotheses.
// Returns the number rejected.
int64_t LeftRightCheck(Winners* left, const Raster<int32_t>& right, int first_disparity,
                       double tolerance);

}  // namespace dimkit::matching
