#include "matching/cost_filter.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace dimkit::matching {
namespace {

// Weight of neighbour q for centre p: exp(-|I(p) - I(q)| / gamma), 1 without a guide. The same
// float expression in both implementations, so they round alike.
inline float SupportWeight(const RasterF* guide, float inv_gamma, int px, int py, int qx, int qy) {
  if (!guide || inv_gamma == 0.f) return 1.f;
  return std::exp(-std::fabs(guide->At(px, py) - guide->At(qx, qy)) * inv_gamma);
}

void CheckGuide(const CostVolume& cost, const RasterF* guide, const CostFilterOptions& options) {
  options.Check();
  if (options.gamma > 0)
    DIMKIT_CHECK_MSG(guide && guide->Width() == cost.Width() && guide->Height() == cost.Height(),
                     "cost filter: the guide must be the reference level's image");
}

}  // namespace

CostVolume FilterCosts(const CostVolume& cost, const RasterF* guide, const CostFilterOptions& options) {
  CheckGuide(cost, guide, options);
  if (options.radius == 0) return cost;
  const int W = cost.Width(), H = cost.Height(), r = options.radius;
  const float inv_gamma = options.gamma > 0 ? float(1.0 / options.gamma) : 0.f;
  const RasterF* g = options.gamma > 0 ? guide : nullptr;
  CostVolume out(cost.Shape());
  const int max_count = cost.Shape().MaxCount();
  tbb::parallel_for(0, H, [&](int y) {
    std::vector<float> sum(max_count), wsum(max_count);
    for (int x = 0; x < W; ++x) {
      const int b = cost.Begin(x, y), n = cost.Count(x, y);
      std::fill(sum.begin(), sum.begin() + n, 0.f);
      std::fill(wsum.begin(), wsum.begin() + n, 0.f);
      for (int qy = std::max(0, y - r); qy <= std::min(H - 1, y + r); ++qy)
        for (int qx = std::max(0, x - r); qx <= std::min(W - 1, x + r); ++qx) {
          // The hypotheses both pixels hold: one contiguous run of the neighbour's cells.
          const int qb = cost.Begin(qx, qy);
          const int lo = std::max(b, qb), hi = std::min(b + n, qb + cost.Count(qx, qy));
          if (lo >= hi) continue;
          const float w = SupportWeight(g, inv_gamma, x, y, qx, qy);
          const uint16_t* src = cost.Cell(qx, qy) + (lo - qb);
          float* s = sum.data() + (lo - b);
          float* ws = wsum.data() + (lo - b);
          for (int k = 0; k < hi - lo; ++k) {
            s[k] += w * float(src[k]);
            ws[k] += w;
          }
        }
      uint16_t* dst = out.Cell(x, y);
      for (int k = 0; k < n; ++k) dst[k] = static_cast<uint16_t>(sum[k] / wsum[k] + 0.5f);
    }
  });
  return out;
}

CostVolume FilterCostsNaive(const CostVolume& cost, const RasterF* guide, const CostFilterOptions& options) {
  CheckGuide(cost, guide, options);
  const int W = cost.Width(), H = cost.Height(), r = options.radius;
  const float inv_gamma = options.gamma > 0 ? float(1.0 / options.gamma) : 0.f;
  const RasterF* g = options.gamma > 0 ? guide : nullptr;
  CostVolume out(cost.Shape());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int d = cost.Begin(x, y); d < cost.Begin(x, y) + cost.Count(x, y); ++d) {
        float s = 0, ws = 0;
        for (int qy = std::max(0, y - r); qy <= std::min(H - 1, y + r); ++qy)
          for (int qx = std::max(0, x - r); qx <= std::min(W - 1, x + r); ++qx) {
            const int qb = cost.Begin(qx, qy);
            if (d < qb || d >= qb + cost.Count(qx, qy)) continue;
            const float w = SupportWeight(g, inv_gamma, x, y, qx, qy);
            s += w * float(cost.At(qx, qy, d, 0));
            ws += w;
          }
        out.Cell(x, y)[d - cost.Begin(x, y)] = static_cast<uint16_t>(s / ws + 0.5f);
      }
  return out;
}

}  // namespace dimkit::matching
