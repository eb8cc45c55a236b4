#include "matching/sgm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/simd.h"

namespace dimkit::matching {
namespace {

// One step of the recurrence: L(d) = C(d) + min(Lp(d), Lp(d +- 1) + P1, minp + P2) - minp for
// d in [b, b + n), with the predecessor's range [bp, bp + np). Returns min_d L(d).
// Values stay below 2^15 (costs <= 1024, P2 <= 2048), so the arithmetic is int16 and the main
// loop compiles to packed signed minima even on baseline SSE2.
DIMKIT_SIMD_CLONES
uint16_t PathStep(const uint16_t* c, int b, int n, const uint16_t* lp, int bp, int np, int minp,
                  int p1, int p2, uint16_t* l, int16_t* pad) {
  // pad[k] = Lp(b - 1 + k) for k in [0, n + 2), or minp + P2 outside the predecessor's range:
  // then a missing neighbour can never win over the jump term, and the loop below has no branch.
  const int16_t jump = static_cast<int16_t>(minp + p2);
  const int16_t P1 = static_cast<int16_t>(p1), M = static_cast<int16_t>(minp);
  int16_t* out = reinterpret_cast<int16_t*>(l);
  const int16_t* cc = reinterpret_cast<const int16_t*>(c);
  if (b == bp && n == np && n >= 2) {
    // Same range as the predecessor (a full cube, the inside of an envelope): no padding.
    const int16_t* lq = reinterpret_cast<const int16_t*>(lp);
    auto cell = [&](int k, int16_t v) { return static_cast<int16_t>(cc[k] + v - M); };
    out[0] = cell(0, std::min({lq[0], jump, static_cast<int16_t>(lq[1] + P1)}));
    int16_t mn = out[0];
    for (int k = 1; k < n - 1; ++k) {
      int16_t v = std::min(lq[k], jump);
      v = std::min(v, static_cast<int16_t>(lq[k - 1] + P1));
      v = std::min(v, static_cast<int16_t>(lq[k + 1] + P1));
      out[k] = cell(k, v);
      mn = std::min(mn, out[k]);
    }
    out[n - 1] = cell(n - 1, std::min({lq[n - 1], jump, static_cast<int16_t>(lq[n - 2] + P1)}));
    return static_cast<uint16_t>(std::min(mn, out[n - 1]));
  }
  const int lo = std::max(b - 1, bp), hi = std::min(b + n + 1, bp + np);  // overlap, [lo, hi)
  if (lo >= hi) {
    std::fill(pad, pad + n + 2, jump);
  } else {
    std::fill(pad, pad + (lo - (b - 1)), jump);
    for (int d = lo; d < hi; ++d) pad[d - (b - 1)] = static_cast<int16_t>(lp[d - bp]);
    std::fill(pad + (hi - (b - 1)), pad + n + 2, jump);
  }
  int16_t mn = std::numeric_limits<int16_t>::max();
  for (int k = 0; k < n; ++k) {
    int16_t v = std::min(pad[k + 1], jump);
    v = std::min(v, static_cast<int16_t>(pad[k] + P1));
    v = std::min(v, static_cast<int16_t>(pad[k + 2] + P1));
    const int16_t o = static_cast<int16_t>(cc[k] + v - M);
    out[k] = o;
    mn = std::min(mn, o);
  }
  return static_cast<uint16_t>(mn);
}

DIMKIT_SIMD_CLONES
void AddInto(uint16_t* s, const uint16_t* l, int n) {
  for (int k = 0; k < n; ++k) s[k] = static_cast<uint16_t>(s[k] + l[k]);
}

inline int Q(double cost) { return static_cast<int>(std::lround(cost * kCostScale)); }

}  // namespace

const std::vector<std::array<int, 2>>& SgmDirections(int paths) {
  static const std::vector<std::array<int, 2>> k16 = {
      {1, 0},  {-1, 0}, {0, 1},  {0, -1}, {1, 1},   {-1, -1}, {1, -1}, {-1, 1},
      {2, 1},  {-2, -1}, {2, -1}, {-2, 1}, {1, 2},  {-1, -2}, {1, -2}, {-1, 2}};
  static const std::vector<std::array<int, 2>> k8(k16.begin(), k16.begin() + 8);
  return paths == 16 ? k16 : k8;
}


CostVolume AggregateSgm(const CostVolume& cost, const RasterF* guide, const SgmOptions& options) {
  options.Check();
  DIMKIT_CHECK(!options.adaptive_p2 || (guide && guide->Width() == cost.Width() &&
                                        guide->Height() == cost.Height()));
  const int W = cost.Width(), H = cost.Height();
  const int p1 = Q(options.p1), p2 = Q(options.p2);
  CostVolume sum(cost.Shape(), 0);
  const int maxc = cost.Shape().MaxCount();
  const float inv_gamma = static_cast<float>(1.0 / options.p2_gamma);
  auto p2_at = [&](int x, int y, int px, int py) {
    return options.adaptive_p2 ? AdaptiveP2(p1, p2, guide->At(x, y), guide->At(px, py), inv_gamma) : p2;
  };
  // Rows of a vertical / diagonal pass are split only when a chunk carries enough cells to pay
  // for a task (small images run each row serially).
  const int grain = static_cast<int>(std::clamp<int64_t>(
      (int64_t(1) << 15) * W * H / std::max<int64_t>(1, cost.Cells()), 64, std::max(64, W)));
  for (const auto& dir : SgmDirections(options.paths)) {
    const int dx = dir[0], dy = dir[1];
    if (dy == 0) {
      // Along rows: sequential in x, rows independent.
      tbb::parallel_for(0, H, [&](int y) {
        std::vector<uint16_t> prev(maxc), cur(maxc);
        std::vector<int16_t> pad(maxc + 2);
        const int xs = dx > 0 ? 0 : W - 1;
        int minp = 0;
        for (int x = xs; x >= 0 && x < W; x += dx) {
          const int b = cost.Begin(x, y), n = cost.Count(x, y);
          const uint16_t* c = cost.Cell(x, y);
          if (x == xs) {
            std::copy(c, c + n, cur.begin());
            minp = *std::min_element(c, c + n);
          } else {
            const int px = x - dx;
            minp = PathStep(c, b, n, prev.data(), cost.Begin(px, y), cost.Count(px, y), minp, p1,
                            p2_at(x, y, px, y), cur.data(), pad.data());
          }
          AddInto(sum.Cell(x, y), cur.data(), n);
          std::swap(prev, cur);
        }
      });
      continue;
    }
    // Across rows: row y needs row y - dy's path costs (|dy| rows kept); pixels of a row are
    // independent of each other.
    const int ady = std::abs(dy);
    std::vector<std::vector<uint16_t>> ring(ady + 1);
    std::vector<std::vector<uint16_t>> ring_min(ady + 1, std::vector<uint16_t>(W));
    const int ys = dy > 0 ? 0 : H - 1;
    for (int step = 0; step < H; ++step) {
      const int y = ys + step * (dy > 0 ? 1 : -1);
      const int slot = step % (ady + 1), pslot = (step - ady + (ady + 1) * 2) % (ady + 1);
      const int py = y - dy;
      const bool has_prev_row = py >= 0 && py < H;
      const int64_t row0 = cost.RowOffset(y);
      const int64_t row_cells = (y + 1 < H ? cost.RowOffset(y + 1) : cost.Cells()) - row0;
      ring[slot].resize(row_cells);
      const int64_t prow0 = has_prev_row ? cost.RowOffset(py) : 0;
      auto row_part = [&](const tbb::blocked_range<int>& rg) {
        thread_local std::vector<int16_t> pad;
        pad.resize(maxc + 2);
        for (int x = rg.begin(); x < rg.end(); ++x) {
          const int b = cost.Begin(x, y), n = cost.Count(x, y);
          const uint16_t* c = cost.Cell(x, y);
          uint16_t* l = ring[slot].data() + (cost.Offset(x, y) - row0);
          const int px = x - dx;
          uint16_t mn;
          if (!has_prev_row || px < 0 || px >= W) {
            std::copy(c, c + n, l);
            mn = *std::min_element(c, c + n);
          } else {
            const uint16_t* lp = ring[pslot].data() + (cost.Offset(px, py) - prow0);
            mn = PathStep(c, b, n, lp, cost.Begin(px, py), cost.Count(px, py), ring_min[pslot][px],
                          p1, p2_at(x, y, px, py), l, pad.data());
          }
          ring_min[slot][x] = mn;
          AddInto(sum.Cell(x, y), l, n);
        }
      };
      if (grain >= W) row_part(tbb::blocked_range<int>(0, W));
      else tbb::parallel_for(tbb::blocked_range<int>(0, W, grain), row_part);
    }
  }
  return sum;
}

Winners SelectWinners(const CostVolume& s, int paths, const SgmOptions& options) {
  const int W = s.Width(), H = s.Height();
  Winners w{RasterF(W, H, kInvalidDepth), Raster<int32_t>(W, H, -1), RasterF(W, H, kInvalidDepth)};
  tbb::parallel_for(0, H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const uint16_t* c = s.Cell(x, y);
      const int n = s.Count(x, y), b = s.Begin(x, y);
      const int k = static_cast<int>(std::min_element(c, c + n) - c);
      int second = std::numeric_limits<int>::max();
      for (int j = 0; j < n; ++j)
        if (std::abs(j - k) > 1) second = std::min(second, int(c[j]));
      const int best = c[k];
      w.confidence.At(x, y) = second == std::numeric_limits<int>::max()
                                  ? 1.f
                                  : float(second - best) / (float(paths) * kCostScale);
      if (options.uniqueness > 0 && second != std::numeric_limits<int>::max() &&
          best > (1 - options.uniqueness) * second)
        continue;
      double idx = b + k;
      if (options.subpixel && k > 0 && k + 1 < n) {
        const double a = c[k - 1], m = c[k], bb = c[k + 1];
        const double den = a - 2 * m + bb;
        if (den > 0) idx += std::clamp((a - bb) / (2 * den), -0.5, 0.5);
      }
      w.best.At(x, y) = b + k;
      w.index.At(x, y) = static_cast<float>(idx);
    }
  });
  return w;
}

Raster<int32_t> RightWinners(const CostVolume& s, int first_disparity) {
  const int W = s.Width(), H = s.Height();
  Raster<int32_t> right(W, H, -1);
  tbb::parallel_for(0, H, [&](int y) {
    std::vector<int> best(W, std::numeric_limits<int>::max());
    for (int x = 0; x < W; ++x) {
      const uint16_t* c = s.Cell(x, y);
      const int b = s.Begin(x, y), n = s.Count(x, y);
      for (int k = 0; k < n; ++k) {
        const int xr = x - (first_disparity + b + k);
        if (xr < 0 || xr >= W) continue;
        if (c[k] < best[xr]) {
          best[xr] = c[k];
          right.At(xr, y) = b + k;
        }
      }
    }
  });
  return right;
}

int64_t LeftRightCheck(Winners* left, const Raster<int32_t>& right, int first_disparity,
                       double tolerance) {
  int64_t rejected = 0;
  const int W = right.Width(), H = right.Height();
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int i = left->best.At(x, y);
      if (i < 0) continue;
      const int xr = x - (first_disparity + i);
      const bool ok = xr >= 0 && xr < W && right.At(xr, y) >= 0 &&
                      std::abs(right.At(xr, y) - i) <= tolerance;
      if (!ok) {
        left->best.At(x, y) = -1;
        left->index.At(x, y) = kInvalidDepth;
        ++rejected;
      }
    }
  return rejected;
}

}  // namespace dimkit::matching
