#include "matching/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

#include <tbb/parallel_for.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/error.h"
#include "core/simd.h"

namespace dimkit::matching {

namespace {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
const bool kHasAvx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#endif

// One channel, branch-free so that it vectorises (AVX2 gathers): out-of-range positions (NaN
// included) sample pixel (0, 0) and are then zeroed.
DIMKIT_SIMD_CLONES
void SampleBilinear1(const float* __restrict img, int W, int H, const float* __restrict mu,
                     const float* __restrict mv, int n, float* __restrict out,
                     uint8_t* __restrict valid) {
  const float umax = static_cast<float>(W - 1), vmax = static_cast<float>(H - 1);
  const int xm = std::max(0, W - 2), ym = std::max(0, H - 2);
  const int dx = W > 1 ? 1 : 0, dy = H > 1 ? W : 0;
  for (int i = 0; i < n; ++i) {
    const float u = mu[i], v = mv[i];
    const bool ok = (u >= 0.f) & (u <= umax) & (v >= 0.f) & (v <= vmax);
    const float uc = ok ? u : 0.f, vc = ok ? v : 0.f;
    const int ix = std::min(static_cast<int>(uc), xm), iy = std::min(static_cast<int>(vc), ym);
    const float fx = uc - ix, fy = vc - iy;
    const int o = iy * W + ix;
    const float p00 = img[o], p01 = img[o + dx], p10 = img[o + dy], p11 = img[o + dy + dx];
    const float top = p00 + fx * (p01 - p00), bot = p10 + fx * (p11 - p10);
    out[i] = ok ? top + fy * (bot - top) : 0.f;
    valid[i] = ok;
  }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
// AVX2: eight positions at a time, the four neighbours by gathers. Same arithmetic, in the same
// order, as SampleBilinear1 (so the results are identical).
__attribute__((target("avx2,fma"))) void SampleBilinear1Avx2(
    const float* __restrict img, int W, int H, const float* __restrict mu,
    const float* __restrict mv, int n, float* __restrict out, uint8_t* __restrict valid) {
  const __m256 zero = _mm256_setzero_ps(), umax = _mm256_set1_ps(float(W - 1)),
               vmax = _mm256_set1_ps(float(H - 1));
  const __m256i xm = _mm256_set1_epi32(std::max(0, W - 2)), ym = _mm256_set1_epi32(std::max(0, H - 2)),
                wv = _mm256_set1_epi32(W), dx = _mm256_set1_epi32(W > 1 ? 1 : 0),
                dy = _mm256_set1_epi32(H > 1 ? W : 0);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 u = _mm256_loadu_ps(mu + i), v = _mm256_loadu_ps(mv + i);
    const __m256 ok = _mm256_and_ps(
        _mm256_and_ps(_mm256_cmp_ps(u, zero, _CMP_GE_OQ), _mm256_cmp_ps(u, umax, _CMP_LE_OQ)),
        _mm256_and_ps(_mm256_cmp_ps(v, zero, _CMP_GE_OQ), _mm256_cmp_ps(v, vmax, _CMP_LE_OQ)));
    const __m256 uc = _mm256_and_ps(u, ok), vc = _mm256_and_ps(v, ok);
    const __m256i ix = _mm256_min_epi32(_mm256_cvttps_epi32(uc), xm);
    const __m256i iy = _mm256_min_epi32(_mm256_cvttps_epi32(vc), ym);
    const __m256 fx = _mm256_sub_ps(uc, _mm256_cvtepi32_ps(ix)), fy = _mm256_sub_ps(vc, _mm256_cvtepi32_ps(iy));
    const __m256i o = _mm256_add_epi32(_mm256_mullo_epi32(iy, wv), ix);
    const __m256 p00 = _mm256_i32gather_ps(img, o, 4);
    const __m256 p01 = _mm256_i32gather_ps(img, _mm256_add_epi32(o, dx), 4);
    const __m256 p10 = _mm256_i32gather_ps(img, _mm256_add_epi32(o, dy), 4);
    const __m256 p11 = _mm256_i32gather_ps(img, _mm256_add_epi32(_mm256_add_epi32(o, dy), dx), 4);
    const __m256 top = _mm256_add_ps(p00, _mm256_mul_ps(fx, _mm256_sub_ps(p01, p00)));
    const __m256 bot = _mm256_add_ps(p10, _mm256_mul_ps(fx, _mm256_sub_ps(p11, p10)));
    const __m256 val = _mm256_add_ps(top, _mm256_mul_ps(fy, _mm256_sub_ps(bot, top)));
    _mm256_storeu_ps(out + i, _mm256_and_ps(val, ok));
    const int m = _mm256_movemask_ps(ok);
    for (int k = 0; k < 8; ++k) valid[i + k] = static_cast<uint8_t>((m >> k) & 1);
  }
  if (i < n) SampleBilinear1(img, W, H, mu + i, mv + i, n - i, out + i, valid + i);
}
#endif

}  // namespace

// Many channels at the same positions (learned features): the offsets and weights once, then
// one gather-and-blend pass per channel.
DIMKIT_SIMD_CLONES
static void SampleChannels(const float* __restrict data, size_t plane, int channels, int W, int H,
                    const float* __restrict mu, const float* __restrict mv, int n,
                    float* __restrict out, uint8_t* __restrict valid) {
  thread_local std::vector<int32_t> offset;
  thread_local std::vector<float> wx, wy;
  offset.resize(n);
  wx.resize(n);
  wy.resize(n);
  const float umax = static_cast<float>(W - 1), vmax = static_cast<float>(H - 1);
  const int xm = std::max(0, W - 2), ym = std::max(0, H - 2);
  for (int i = 0; i < n; ++i) {
    const float u = mu[i], v = mv[i];
    const bool ok = (u >= 0.f) & (u <= umax) & (v >= 0.f) & (v <= vmax);
    const float uc = ok ? u : 0.f, vc = ok ? v : 0.f;
    const int ix = std::min(static_cast<int>(uc), xm), iy = std::min(static_cast<int>(vc), ym);
    offset[i] = iy * W + ix;
    wx[i] = ok ? uc - ix : 0.f;
    wy[i] = ok ? vc - iy : 0.f;
    valid[i] = ok;
  }
  const int dx = W > 1 ? 1 : 0, dy = H > 1 ? W : 0;
  const int32_t* __restrict o = offset.data();
  const float* __restrict fx = wx.data();
  const float* __restrict fy = wy.data();
  for (int c = 0; c < channels; ++c) {
    const float* __restrict p = data + c * plane;
    float* __restrict dst = out + size_t(c) * n;
    for (int i = 0; i < n; ++i) {
      const float p00 = p[o[i]], p01 = p[o[i] + dx], p10 = p[o[i] + dy], p11 = p[o[i] + dy + dx];
      const float top = p00 + fx[i] * (p01 - p00), bot = p10 + fx[i] * (p11 - p10);
      dst[i] = valid[i] ? top + fy[i] * (bot - top) : 0.f;
    }
  }
}

void SampleBilinear(const PlanarImage& src, const float* mu, const float* mv, size_t n,
                    float* out, uint8_t* valid) {
  const size_t plane = static_cast<size_t>(src.width) * src.height;
  if (src.channels > 1) {
    SampleChannels(src.data.data(), plane, src.channels, src.width, src.height, mu, mv,
                   static_cast<int>(n), out, valid);
    return;
  }
  for (int c = 0; c < src.channels; ++c)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (kHasAvx2)
      SampleBilinear1Avx2(src.data.data() + c * plane, src.width, src.height, mu, mv,
                          static_cast<int>(n), out + c * n, valid);
    else
#endif
      SampleBilinear1(src.data.data() + c * plane, src.width, src.height, mu, mv,
                      static_cast<int>(n), out + c * n, valid);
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

namespace {

DIMKIT_SIMD_CLONES
void AccumulateValid(const float* s, size_t n, float* sum, uint8_t* count) {
  for (size_t i = 0; i < n; ++i) {
    const bool ok = s[i] == s[i];
    sum[i] += ok ? s[i] : 0.f;
    count[i] = static_cast<uint8_t>(count[i] + ok);
  }
}

}  // namespace

CostVolume PlaneSweep(int width, int height, const std::vector<SweepQuery>& queries,
                      const Hypotheses& hypotheses, Envelope envelope,
                      const SweepOptions& options, SweepStats* stats, Progress* progress) {
  options.Check();
  DIMKIT_CHECK(!queries.empty() && queries.size() < 256);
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
    thread_local std::vector<float> sum;
    thread_local std::vector<uint8_t> count;
    const bool mean = options.aggregation == Aggregation::kMean || nq == 1;
    thread_local std::vector<uint8_t> needed, fast;
    needed.resize(tn);
    fast.assign(nq, options.fast_paths ? 1 : 0);
    r.needed = needed.data();
    for (int d = dlo; d <= dhi; ++d) {
      const double value = hypotheses.Value(d);
      for (int y = 0; y < r.h; ++y) {
        const int32_t* begin = volume.Shape().begin.Row(r.y0 + y) + r.x0;
        const int32_t* cnt = volume.Shape().count.Row(r.y0 + y) + r.x0;
        for (int x = 0; x < r.w; ++x) needed[size_t(y) * r.w + x] = d >= begin[x] && d < begin[x] + cnt[x];
      }
      if (mean) {
        sum.assign(tn, 0.f);
        count.assign(tn, 0);
      }
      for (int q = 0; q < nq; ++q) {
        float* sq = sims.data() + (mean ? 0 : q * tn);
        // The fast path first (a similarity without one says so once per tile, so NCC's
        // integer-shift path does not pay for positions it never reads).
        bool done = false, mapped = false;
        if (fast[q]) {
          queries[q].warp->Map(value, r.rx0, r.ry0, r.rw, r.rh, mu.data(), mv.data());
          mapped = true;
          done = queries[q].similarity->ComputeWarped(r, mu.data(), mv.data(), sq);
          fast[q] = done;
        }
        if (!done) {
          const PlanarImage& src = queries[q].similarity->QuerySource();
          samples.resize(rn * src.channels);
          if (!queries[q].warp->SampleIntegerShift(src, value, r.rx0, r.ry0, r.rw, r.rh,
                                                   samples.data(), valid.data())) {
            if (!mapped) queries[q].warp->Map(value, r.rx0, r.ry0, r.rw, r.rh, mu.data(), mv.data());
            SampleBilinear(src, mu.data(), mv.data(), rn, samples.data(), valid.data());
          }
          queries[q].similarity->Compute(r, samples.data(), valid.data(), sq);
        }
        // The mean as a running sum (vectorises); best-k keeps every query's similarities.
        if (mean) AccumulateValid(sq, tn, sum.data(), count.data());
      }
      for (int y = 0; y < r.h; ++y) {
        const int Y = r.y0 + y;
        const int32_t* begin = volume.Shape().begin.Row(Y) + r.x0;
        const int32_t* cnt = volume.Shape().count.Row(Y) + r.x0;
        for (int x = 0; x < r.w; ++x) {
          const int b = begin[x];
          if (d < b || d >= b + cnt[x]) continue;
          const size_t i = static_cast<size_t>(y) * r.w + x;
          float s;
          if (mean) {
            s = count[i] ? sum[i] / count[i] : std::numeric_limits<float>::quiet_NaN();
          } else {
            for (int q = 0; q < nq; ++q) cell[q] = sims[q * tn + i];
            s = AggregateSimilarities(cell.data(), nq, options.aggregation, options.best_k);
          }
          volume.Cell(r.x0 + x, Y)[d - b] = QuantiseCost(CostOf(s, range));
        }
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
