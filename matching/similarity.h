// Per-pair similarities: what the plane sweep compares once it has brought a query's samples
// into the reference grid. The sweep knows nothing of NCC or learned features: it samples the
// channels a PairSimilarity exposes at the warped positions (bilinear) and hands them over.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/raster.h"
#include "matching/options.h"

namespace dimkit::matching {

// Channel-planar float image: channel c, pixel (x, y) at data[(c * height + y) * width + x].
struct PlanarImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> data;
  const float* Channel(int c) const { return data.data() + static_cast<size_t>(c) * width * height; }
  static PlanarImage FromRaster(const RasterF& r);
};

// Reference tile [x0, x0 + w) x [y0, y0 + h) and the region around it whose query samples the
// similarity needs: [rx0, rx0 + rw) x [ry0, ry0 + rh), the tile grown by Margin() and clipped
// to the reference image.
struct TileRegion {
  int x0, y0, w, h;
  int rx0, ry0, rw, rh;
  // w x h, 1 where the cell lies in the pixel's envelope for this hypothesis (a similarity may
  // skip the others: their results are not stored); null = every pixel.
  const uint8_t* needed = nullptr;
};

class PairSimilarity {
 public:
  enum class Range {
    kSigned,  // S in [-1, 1]: cost (1 - S) / 2 (NCC, cosine)
    kUnit,    // S in [0, 1]: cost 1 - S (a learned decision network)
  };
  virtual ~PairSimilarity() = default;
  virtual Range SimilarityRange() const = 0;
  // True when a similarity compares single pixels (a learned one), false when it pools a window
  // itself (NCC): the sweep's costs of a point-wise one go through MatchOptions::learned_filter.
  virtual bool PointWise() const { return false; }
  // Pixels of query samples needed on each side of a pixel.
  virtual int Margin() const = 0;
  // The channels the sweep samples (the query image, or its features).
  virtual const PlanarImage& QuerySource() const = 0;
  // sampled: QuerySource().channels planes of rw x rh samples at the warped positions of the
  // region, valid: rw x rh, 1 where the sample lies inside the query. out: w x h similarities
  // of the tile, NaN = no similarity. Called concurrently from several threads.
  virtual void Compute(const TileRegion& r, const float* sampled, const uint8_t* valid,
                       float* out) const = 0;
  // The fast path, when the similarity has one: the tile's similarities straight from the
  // warped positions (mu, mv: rw x rh of the region, PairWarp::Map's output; NaN = none),
  // reading its own layout of the query instead of sampled planes. Must equal Compute on
  // SampleBilinear's planes within the tolerance its tests state. Returns false, doing
  // nothing, when there is none: the sweep then samples and calls Compute.
  virtual bool ComputeWarped(const TileRegion& r, const float* mu, const float* mv,
                             float* out) const {
    (void)r, (void)mu, (void)mv, (void)out;
    return false;
  }
};

// Normalised cross-correlation over a (2 r + 1)^2 window, computed with running box sums (cost
// independent of the window size). Windows are clipped at the reference border; a window with
// a sample outside the query, or with a grey-level std below min_std in either image, gives no
// similarity. The reference's window sums are computed once, at construction.
// The reference's window sums over clipped windows: sample count, sum, and sum of squared
// deviations (negative = flat window, no similarity). One per reference and level, shared by
// all its queries (at 4000 x 3000 each copy is 144 MB).
struct NccReference {
  Raster<float> n, sum, dev2;
  NccReference(const RasterF& reference, const NccOptions& options);
};

class NccSimilarity : public PairSimilarity {
 public:
  NccSimilarity(const RasterF& reference, const RasterF& query, const NccOptions& options);
  NccSimilarity(const RasterF& reference, std::shared_ptr<const NccReference> stats,
                const RasterF& query, const NccOptions& options);
  Range SimilarityRange() const override { return Range::kSigned; }
  int Margin() const override { return options_.radius; }
  const PlanarImage& QuerySource() const override { return query_; }
  void Compute(const TileRegion& r, const float* sampled, const uint8_t* valid,
               float* out) const override;

 private:
  NccOptions options_;
  const RasterF& reference_;
  PlanarImage query_;
  std::shared_ptr<const NccReference> stats_;
};

// Cost of an aggregated similarity: (1 - S) / 2 or 1 - S; no similarity at all = the cost of
// S = 0 (uncorrelated), which neither favours nor rules out the hypothesis.
inline float CostOf(float s, PairSimilarity::Range range) {
  if (!(s == s)) s = 0;
  return range == PairSimilarity::Range::kSigned ? (1 - s) * 0.5f : 1 - s;
}

}  // namespace dimkit::matching
