#include "matching/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace dimkit::matching {

void SampleBilinear(const PlanarImage& src, const float* mu, const float* mv, size_t n,
                    float* out, uint8_t* valid) {
  const int W = src.width, H = src.height, C = src.channels;
  const float umax = static_cast<float>(W - 1), vmax = static_cast<float>(H - 1);
  const size_t plane = static_cast<size_t>(W) * H;
  for (size_t i = 0; i < n; ++i) {
    const float u = mu[i], v = mv[i];
    // NaN fails both comparisons and lands here too.
    if (!(u >= 0 && u <= umax && v >= 0 && v <= vmax)) {
      valid[i] = 0;
      for (int c = 0; c < C; ++c) out[c * n + i] = 0;
      continue;
    }
    valid[i] = 1;
    const int ix = std::min(static_cast<int>(u), std::max(0, W - 2));
    const int iy = std::min(static_cast<int>(v), std::max(0, H - 2));
    const float fx = u - ix, fy = v - iy;
    const int dx = W > 1 ? 1 : 0;
    const size_t dy = H > 1 ? static_cast<size_t>(W) : 0;
    const size_t o = static_cast<size_t>(iy) * W + ix;
    for (int c = 0; c < C; ++c) {
      const float* p = src.data.data() + c * plane + o;
      const float top = p[0] + fx * (p[dx] - p[0]);
      const float bot = p[dy] + fx * (p[dy + dx] - p[dy]);
      out[c * n + i] = top + fy * (bot - top);
    }
  }
}

float AggregateSimilarities(const float* s, int n, Aggregation aggregation, int k) {
  float best[32];
  int m = 0;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    if (!(s[i] == s[i])) continue;
    if (aggregation == Aggregation::kMean || n > 32) {
      sum += s[i];
      ++m;
    } else {
      best[m++] = s[i];
    }
  }
  if (m == 0) return std::numeric_limits<float>::quiet_NaN();
  if (aggregation == Aggregation::kMean || n > 32) return static_cast<float>(sum / m);
  const int take = std::min(k, m);
  std::partial_sort(best, best + take, best + m, std::greater<float>());
  for (int i = 0; i < take; ++i) sum += best[i];
  return static_cast<float>(sum / take);
}

CostVolume PlaneSweep(int width, int height, const std::vector<SweepQuery>& queries,
                      const Hypotheses& hypotheses, Envelope envelope,
                      const SweepOptions& options, SweepStats* stats, Progress* progress) {
  options.Check();
  DIMKIT_CHECK(!queries.empty());
  DIMKIT_CHECK(envelope.width == width && envelope.height == height);
  DIMKIT_CHECK(envelope.depth == hypotheses.count);
  const auto t0 = std::chrono::steady_clock::now();
  const PairSimilarity::Range range = queries[0].similarity->SimilarityRange();
  int margin = 0;
  for (const SweepQuery& q : queries) {
    DIMKIT_CHECK(q.similarity->SimilarityRange() == range);
    margin = std::max(margin, q.similarity->Margin());
  }
  CostVolume volume(std::move(envelope));
  const int T = options.tile, tiles_x = (width + T - 1) / T, tiles_y = (height + T - 1) / T;
  const int nq = static_cast<int>(queries.size());
  std::atomic<int64_t> cells{0};
  tbb::parallel_for(0, tiles_x * tiles_y, [&](int tile) {
    TileRegion r;
    r.x0 = (tile % tiles_x) * T;
    r.y0 = (tile / tiles_x) * T;
    r.w = std::min(T, width - r.x0);
    r.h = std::min(T, height - r.y0);
    r.rx0 = std::max(0, r.x0 - margin);
    r.ry0 = std::max(0, r.y0 - margin);
    r.rw = std::min(width, r.x0 + r.w + margin) - r.rx0;
    r.rh = std::min(height, r.y0 + r.h + margin) - r.ry0;
    int dlo = volume.Depth(), dhi = -1;
    for (int y = r.y0; y < r.y0 + r.h; ++y)
      for (int x = r.x0; x < r.x0 + r.w; ++x) {
        dlo = std::min(dlo, volume.Begin(x, y));
        dhi = std::max(dhi, volume.Begin(x, y) + volume.Count(x, y) - 1);
      }
    const size_t rn = static_cast<size_t>(r.rw) * r.rh, tn = static_cast<size_t>(r.w) * r.h;
    thread_local std::vector<float> mu, mv, samples, sims, cell;
    thread_local std::vector<uint8_t> valid;
    mu.resize(rn);
    mv.resize(rn);
    valid.resize(rn);
    sims.resize(tn * nq);
    cell.resize(nq);
    for (int d = dlo; d <= dhi; ++d) {
      const double value = hypotheses.Value(d);
      for (int q = 0; q < nq; ++q) {
        const PlanarImage& src = queries[q].similarity->QuerySource();
        samples.resize(rn * src.channels);
        queries[q].warp->Map(value, r.rx0, r.ry0, r.rw, r.rh, mu.data(), mv.data());
        SampleBilinear(src, mu.data(), mv.data(), rn, samples.data(), valid.data());
        queries[q].similarity->Compute(r, samples.data(), valid.data(), sims.data() + q * tn);
      }
      for (int y = 0; y < r.h; ++y)
        for (int x = 0; x < r.w; ++x) {
          const int X = r.x0 + x, Y = r.y0 + y;
          const int b = volume.Begin(X, Y);
          if (d < b || d >= b + volume.Count(X, Y)) continue;
          const size_t i = static_cast<size_t>(y) * r.w + x;
          for (int q = 0; q < nq; ++q) cell[q] = sims[q * tn + i];
          const float s = AggregateSimilarities(cell.data(), nq, options.aggregation, options.best_k);
          volume.Cell(X, Y)[d - b] = QuantiseCost(CostOf(s, range));
        }
    }
    cells += static_cast<int64_t>(tn) * std::max(0, dhi - dlo + 1) * nq;
    if (progress) progress->Advance();
  });
  if (stats) {
    stats->cost_cells += cells.load();
    stats->volume_cells += volume.Cells();
    stats->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return volume;
}

}  // namespace dimkit::matching
