// The plane sweep: for every reference pixel and every hypothesis of its envelope, the
// similarity with each query at the warped position, aggregated over the queries into one cost.
//
// Tiles of the reference are processed in parallel; within a tile, hypotheses outer and queries
// inner, so warps (homographies or tile-local grids) are made on the fly and never stored for
// all hypotheses, and the best-k aggregation sees every query's similarity of a cell at once.
#pragma once

#include <cstdint>
#include <vector>

#include "core/progress.h"
#include "matching/cost_volume.h"
#include "matching/geometry.h"
#include "matching/similarity.h"

namespace dimkit::matching {

struct SweepQuery {
  const PairSimilarity* similarity;
  const PairWarp* warp;
};

struct SweepStats {
  int64_t cost_cells = 0;    // pixels x hypotheses x queries evaluated (the tiles' ranges)
  int64_t volume_cells = 0;  // cells stored (the envelope)
  double seconds = 0;
};

// Bilinear samples of `src` at (mu, mv), n positions: channel c into out[c * n + i]; valid[i]
// = 1 where (mu, mv) lies within the pixel centres [0, W - 1] x [0, H - 1], else 0 and the
// samples are 0.
void SampleBilinear(const PlanarImage& src, const float* mu, const float* mv, size_t n,
                    float* out, uint8_t* valid);

// Aggregates n per-query similarities of one cell (NaN = none) into one (NaN when all are none).
float AggregateSimilarities(const float* s, int n, Aggregation aggregation, int k);

// Costs over `envelope` (width x height of the reference at this level). All similarities must
// share one SimilarityRange.
CostVolume PlaneSweep(int width, int height, const std::vector<SweepQuery>& queries,
                      const Hypotheses& hypotheses, Envelope envelope,
                      const SweepOptions& options, SweepStats* stats = nullptr,
                      Progress* progress = nullptr);

}  // namespace dimkit::matching
