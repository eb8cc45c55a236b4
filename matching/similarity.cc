#include "matching/similarity.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/simd.h"

namespace dimkit::matching {
namespace {
constexpr float kOffset = 127.5f;
}  // namespace

void NccTile(const TileRegion& t, const float* q, const uint8_t* valid, const RasterF& reference,
             const Raster<float>& n, const Raster<float>& sum, const Raster<float>& dev2,
             const NccOptions& options, float* out);

PlanarImage PlanarImage::FromRaster(const RasterF& r) {
  PlanarImage p;
  p.width = r.Width();
  p.height = r.Height();
  p.channels = 1;
  p.data = r.Vector();
  return p;
}

NccReference::NccReference(const RasterF& reference, const NccOptions& options) {
  options.Check();
  const int W = reference.Width(), H = reference.Height(), r = options.radius;
  n = Raster<float>(W, H);
  sum = Raster<float>(W, H);
  dev2 = Raster<float>(W, H);
  // Summed-area tables in double: exact enough for any image size.
  std::vector<double> s1((W + 1) * size_t(H + 1), 0), s2 = s1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double v = reference.At(x, y) - kOffset;
      const size_t i = (y + 1) * size_t(W + 1) + x + 1;
      s1[i] = v + s1[i - 1] + s1[i - W - 1] - s1[i - W - 2];
      s2[i] = v * v + s2[i - 1] + s2[i - W - 1] - s2[i - W - 2];
    }
  const double min_var = options.min_std * options.min_std;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int xa = std::max(0, x - r), xb = std::min(W, x + r + 1);
      const int ya = std::max(0, y - r), yb = std::min(H, y + r + 1);
      auto box = [&](const std::vector<double>& s) {
        return s[yb * size_t(W + 1) + xb] - s[ya * size_t(W + 1) + xb] - s[yb * size_t(W + 1) + xa] +
               s[ya * size_t(W + 1) + xa];
      };
      const double cnt = double(xb - xa) * (yb - ya), a = box(s1), b = box(s2);
      const double d2 = b - a * a / cnt;
      n.At(x, y) = static_cast<float>(cnt);
      sum.At(x, y) = static_cast<float>(a);
      dev2.At(x, y) = d2 / cnt < std::max(min_var, 1e-12) ? -1.f : static_cast<float>(d2);
    }
}

NccSimilarity::NccSimilarity(const RasterF& reference, const RasterF& query,
                             const NccOptions& options)
    : NccSimilarity(reference, std::make_shared<NccReference>(reference, options), query, options) {}

NccSimilarity::NccSimilarity(const RasterF& reference, std::shared_ptr<const NccReference> stats,
                             const RasterF& query, const NccOptions& options)
    : options_(options), reference_(reference), query_(PlanarImage::FromRaster(query)),
      stats_(std::move(stats)) {
  options_.Check();
  DIMKIT_CHECK(stats_->n.Width() == reference.Width() && stats_->n.Height() == reference.Height());
  // Both images centred on mid-grey: float window sums then lose far less to cancellation.
  for (float& v : query_.data) v -= kOffset;
}

void NccSimilarity::Compute(const TileRegion& t, const float* q, const uint8_t* valid,
                            float* out) const {
  NccTile(t, q, valid, reference_, stats_->n, stats_->sum, stats_->dev2, options_, out);
}

// The kernel, apart from the virtual method so that it can be compiled for AVX2 too.
DIMKIT_SIMD_CLONES
void NccTile(const TileRegion& t, const float* q, const uint8_t* valid, const RasterF& reference_,
             const Raster<float>& n_, const Raster<float>& sum_, const Raster<float>& dev2_,
             const NccOptions& options_, float* out) {
  const int r = options_.radius, rw = t.rw, rh = t.rh, w = t.w;
  // Horizontal window sums of q, q^2, r q and the invalid count, for the tile's columns only.
  thread_local std::vector<float> hs;
  hs.resize(4 * size_t(rh) * w);
  float* h1 = hs.data();
  float* h2 = h1 + size_t(rh) * w;
  float* h3 = h2 + size_t(rh) * w;
  float* h4 = h3 + size_t(rh) * w;
  const int cx0 = t.x0 - t.rx0;  // tile's first column inside the region
  // Per region row: the four quantities (vectorised), their prefix sums in double (four
  // independent chains, exact enough for any row), then window sums as differences of prefix
  // sums: contiguous for the columns whose window is not clipped by the reference border.
  thread_local std::vector<double> prefix;
  prefix.resize(4 * size_t(rw + 1));
  double* __restrict p1 = prefix.data();
  double* __restrict p2 = p1 + rw + 1;
  double* __restrict p3 = p2 + rw + 1;
  double* __restrict p4 = p3 + rw + 1;
  // Tile columns x whose window [x + cx0 - r, x + cx0 + r] lies inside the region: [xa, xb).
  const int xa = std::clamp(r - cx0, 0, w), xb = std::clamp(rw - r - cx0, xa, w);
  for (int y = 0; y < rh; ++y) {
    const float* __restrict qr = q + size_t(y) * rw;
    const uint8_t* __restrict vr = valid + size_t(y) * rw;
    const float* __restrict ref = reference_.Row(t.ry0 + y) + t.rx0;
    // The four chains are latency-bound; the products ride along for free.
    double a = 0, b = 0, c = 0, d = 0;
    p1[0] = p2[0] = p3[0] = p4[0] = 0;
    for (int j = 0; j < rw; ++j) {
      const float v = qr[j];
      a += v;
      b += v * v;
      c += v * (ref[j] - kOffset);
      d += vr[j] ? 0.0 : 1.0;
      p1[j + 1] = a; p2[j + 1] = b; p3[j + 1] = c; p4[j + 1] = d;
    }
    float* __restrict o1 = h1 + size_t(y) * w;
    float* __restrict o2 = h2 + size_t(y) * w;
    float* __restrict o3 = h3 + size_t(y) * w;
    float* __restrict o4 = h4 + size_t(y) * w;
    auto clipped = [&](int x) {
      const int hi = std::min(rw, cx0 + x + r + 1), lo = std::max(0, cx0 + x - r);
      o1[x] = float(p1[hi] - p1[lo]); o2[x] = float(p2[hi] - p2[lo]);
      o3[x] = float(p3[hi] - p3[lo]); o4[x] = float(p4[hi] - p4[lo]);
    };
    for (int x = 0; x < xa; ++x) clipped(x);
    const int sh = cx0 + r + 1, sl = cx0 - r;
    for (int x = xa; x < xb; ++x) o1[x] = float(p1[x + sh] - p1[x + sl]);
    for (int x = xa; x < xb; ++x) o2[x] = float(p2[x + sh] - p2[x + sl]);
    for (int x = xa; x < xb; ++x) o3[x] = float(p3[x + sh] - p3[x + sl]);
    for (int x = xa; x < xb; ++x) o4[x] = float(p4[x + sh] - p4[x + sl]);
    for (int x = xb; x < w; ++x) clipped(x);
  }
  // Vertical sums over the window rows, one tile row at a time (vectorises over x: the
  // restrict-qualified pointers tell the compiler the buffers do not overlap).
  thread_local std::vector<float> vs;
  vs.assign(4 * size_t(w), 0.f);
  float* __restrict v1 = vs.data();
  float* __restrict v2 = v1 + w;
  float* __restrict v3 = v2 + w;
  float* __restrict v4 = v3 + w;
  const int cy0 = t.y0 - t.ry0;
  int hi = std::max(0, cy0 - r), lo = hi;
  const float min_var = static_cast<float>(options_.min_std * options_.min_std);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < t.h; ++y) {
    const int want_hi = std::min(rh, cy0 + y + r + 1), want_lo = std::max(0, cy0 + y - r);
    // A row enters (sign 1) or leaves (sign -1) the window; times +-1 is exact in float.
    auto slide = [&](int row, float sign) {
      const size_t o = size_t(row) * w;
      const float* __restrict a1 = h1 + o;
      const float* __restrict a2 = h2 + o;
      const float* __restrict a3 = h3 + o;
      const float* __restrict a4 = h4 + o;
      for (int x = 0; x < w; ++x) {
        v1[x] += sign * a1[x]; v2[x] += sign * a2[x]; v3[x] += sign * a3[x]; v4[x] += sign * a4[x];
      }
    };
    for (; hi < want_hi; ++hi) slide(hi, 1.f);
    for (; lo < want_lo; ++lo) slide(lo, -1.f);
    const float* __restrict n = n_.Row(t.y0 + y) + t.x0;
    const float* __restrict sr = sum_.Row(t.y0 + y) + t.x0;
    const float* __restrict dr = dev2_.Row(t.y0 + y) + t.x0;
    float* __restrict o = out + size_t(y) * w;
    for (int x = 0; x < w; ++x) {
      const float inv_n = 1.f / n[x];
      const float dq = v2[x] - v1[x] * v1[x] * inv_n;
      const float cov = v3[x] - sr[x] * v1[x] * inv_n;
      const bool ok = (v4[x] < 0.5f) & (dr[x] > 0.f) & (dq > min_var * n[x]);
      float s = cov / std::sqrt(std::max(dr[x] * dq, 1e-20f));
      s = std::min(1.f, std::max(-1.f, s));
      o[x] = ok ? s : nan;
    }
  }
}

}  // namespace dimkit::matching
