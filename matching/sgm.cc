#include "matching/sgm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace dimkit::matching {
namespace {

// One step of the recurrence: L(d) = C(d) + min(Lp(d), Lp(d +- 1) + P1, minp + P2) - minp for
// d in [b, b + n), with the predecessor's range [bp, bp + np). Returns min_d L(d).
inline uint16_t PathStep(const uint16_t* c, int b, int n, const uint16_t* lp, int bp, int np,
                         int minp, int p1, int p2, uint16_t* l, uint16_t* pad) {
  // pad[k] = Lp(b - 1 + k) for k in [0, n + 2), or minp + P2 outside the predecessor's range:
  // then a missing neighbour can never win over the jump term, and the loop below has no branch.
  const int jump = minp + p2;
  for (int k = 0; k < n + 2; ++k) {
    const int d = b - 1 + k - bp;
    pad[k] = static_cast<uint16_t>(d >= 0 && d < np ? lp[d] : jump);
  }
  int mn = std::numeric_limits<int>::max();
  for (int k = 0; k < n; ++k) {
    int v = std::min<int>(pad[k + 1], jump);
    v = std::min(v, pad[k] + p1);
    v = std::min(v, pad[k + 2] + p1);
    const int out = c[k] + v - minp;
    l[k] = static_cast<uint16_t>(out);
    mn = std::min(mn, out);
  }
  return static_cast<uint16_t>(mn);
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

int AdaptiveP2(int p1, int p2, float grey_p, float grey_prev, const SgmOptions& options) {
  if (!options.adaptive_p2) return p2;
  const double g = std::fabs(double(grey_p) - double(grey_prev));
  return std::max(p1, static_cast<int>(std::lround(p2 / (1.0 + g / options.p2_gamma))));
}

CostVolume AggregateSgm(const CostVolume& cost, const RasterF* guide, const SgmOptions& options) {
  options.Check();
  DIMKIT_CHECK(!options.adaptive_p2 || (guide && guide->Width() == cost.Width() &&
                                        guide->Height() == cost.Height()));
  const int W = cost.Width(), H = cost.Height();
  const int p1 = Q(options.p1), p2 = Q(options.p2);
  CostVolume sum(cost.Shape(), 0);
  const int maxc = cost.Shape().MaxCount();
  auto p2_at = [&](int x, int y, int px, int py) {
    return options.adaptive_p2 ? AdaptiveP2(p1, p2, guide->At(x, y), guide->At(px, py), options) : p2;
  };
  for (const auto& dir : SgmDirections(options.paths)) {
    const int dx = dir[0], dy = dir[1];
    if (dy == 0) {
      // Along rows: sequential in x, rows independent.
      tbb::parallel_for(0, H, [&](int y) {
        std::vector<uint16_t> prev(maxc), cur(maxc), pad(maxc + 2);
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
          uint16_t* s = sum.Cell(x, y);
          for (int k = 0; k < n; ++k) s[k] = static_cast<uint16_t>(s[k] + cur[k]);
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
      tbb::parallel_for(tbb::blocked_range<int>(0, W, 64), [&](const tbb::blocked_range<int>& rg) {
        std::vector<uint16_t> pad(maxc + 2);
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
          uint16_t* s = sum.Cell(x, y);
          for (int k = 0; k < n; ++k) s[k] = static_cast<uint16_t>(s[k] + l[k]);
        }
      });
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
