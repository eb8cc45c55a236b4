// Window aggregation of a cost volume before SGM, for similarities that compare single pixels.
//
// NCC compares (2 r + 1)^2 windows, so its costs are already pooled over a neighbourhood; a
// learned cosine or MLP compares one feature vector with another, and its costs carry the
// per-pixel noise of the network into SGM. Averaging each hypothesis's cost over a small window
// (the cost aggregation that MC-CNN and its followers run before SGM) removes that noise where
// the surface is smooth. Weighting the neighbours by their grey-level likeness to the centre
// (adaptive support weights, Yoon & Kweon 2006) keeps the window from averaging across an
// object edge, which would fatten the foreground.
//
// A neighbour contributes to hypothesis d only when d lies in its envelope, so the result is a
// weighted mean over the neighbours that hold d (the centre always does).
#pragma once

#include "core/raster.h"
#include "matching/cost_volume.h"
#include "matching/options.h"

namespace dimkit::matching {

// The filtered volume (same envelope). `guide` is the reference image on 0-255 grey levels;
// it may be null when options.gamma is 0 (plain box mean). Identity when options.radius is 0.
CostVolume FilterCosts(const CostVolume& cost, const RasterF* guide, const CostFilterOptions& options);

// Reference implementation, one cell at a time through CostVolume::At (tests).
CostVolume FilterCostsNaive(const CostVolume& cost, const RasterF* guide, const CostFilterOptions& options);

}  // namespace dimkit::matching
