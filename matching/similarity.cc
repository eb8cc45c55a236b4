#include "matching/similarity.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace dimkit::matching {
namespace {
constexpr float kOffset = 127.5f;
}  // namespace

PlanarImage PlanarImage::FromRaster(const RasterF& r) {
  PlanarImage p;
  p.width = r.Width();
  p.height = r.Height();
  p.channels = 1;
  p.data = r.Vector();
  return p;
}

NccSimilarity::NccSimilarity(const RasterF& reference, const RasterF& query,
                             const NccOptions& options)
    : options_(options), reference_(reference), query_(PlanarImage::FromRaster(query)) {
  options_.Check();
  // Both images centred on mid-grey: float window sums then lose far less to cancellation.
  for (float& v : query_.data) v -= kOffset;
  const int W = reference.Width(), H = reference.Height(), r = options_.radius;
  n_ = Raster<float>(W, H);
  sum_ = Raster<float>(W, H);
  dev2_ = Raster<float>(W, H);
  // Summed-area tables in double: exact enough for any image size.
  std::vector<double> s1((W + 1) * size_t(H + 1), 0), s2 = s1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double v = reference.At(x, y) - kOffset;
      const size_t i = (y + 1) * size_t(W + 1) + x + 1;
      s1[i] = v + s1[i - 1] + s1[i - W - 1] - s1[i - W - 2];
      s2[i] = v * v + s2[i - 1] + s2[i - W - 1] - s2[i - W - 2];
    }
  const double min_var = options_.min_std * options_.min_std;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int xa = std::max(0, x - r), xb = std::min(W, x + r + 1);
      const int ya = std::max(0, y - r), yb = std::min(H, y + r + 1);
      auto box = [&](const std::vector<double>& s) {
        return s[yb * size_t(W + 1) + xb] - s[ya * size_t(W + 1) + xb] - s[yb * size_t(W + 1) + xa] +
               s[ya * size_t(W + 1) + xa];
      };
      const double n = double(xb - xa) * (yb - ya), a = box(s1), b = box(s2);
      const double dev2 = b - a * a / n;
      n_.At(x, y) = static_cast<float>(n);
      sum_.At(x, y) = static_cast<float>(a);
      dev2_.At(x, y) = dev2 / n < std::max(min_var, 1e-12) ? -1.f : static_cast<float>(dev2);
    }
}

void NccSimilarity::Compute(const TileRegion& t, const float* q, const uint8_t* valid,
                            float* out) const {
  const int r = options_.radius, rw = t.rw, rh = t.rh, w = t.w;
  // Horizontal window sums of q, q^2, r q and the invalid count, for the tile's columns only.
  thread_local std::vector<float> hs;
  hs.resize(4 * size_t(rh) * w);
  float* h1 = hs.data();
  float* h2 = h1 + size_t(rh) * w;
  float* h3 = h2 + size_t(rh) * w;
  float* h4 = h3 + size_t(rh) * w;
  const int cx0 = t.x0 - t.rx0;  // tile's first column inside the region
  for (int y = 0; y < rh; ++y) {
    const float* qr = q + size_t(y) * rw;
    const uint8_t* vr = valid + size_t(y) * rw;
    const float* ref = reference_.Row(t.ry0 + y) + t.rx0;
    float a = 0, b = 0, c = 0, d = 0;
    // Window of tile column x covers region columns [x + cx0 - r, x + cx0 + r] clipped.
    const int first = std::max(0, cx0 - r);
    int hi = first;  // next column to add
    int lo = first;  // next column to remove
    for (int x = 0; x < w; ++x) {
      const int want_hi = std::min(rw, cx0 + x + r + 1), want_lo = std::max(0, cx0 + x - r);
      for (; hi < want_hi; ++hi) {
        const float v = qr[hi];
        a += v; b += v * v; c += v * (ref[hi] - kOffset); d += vr[hi] ? 0.f : 1.f;
      }
      for (; lo < want_lo; ++lo) {
        const float v = qr[lo];
        a -= v; b -= v * v; c -= v * (ref[lo] - kOffset); d -= vr[lo] ? 0.f : 1.f;
      }
      const size_t o = size_t(y) * w + x;
      h1[o] = a; h2[o] = b; h3[o] = c; h4[o] = d;
    }
  }
  // Vertical sums over the window rows, one tile row at a time (vectorises over x).
  thread_local std::vector<float> vs;
  vs.assign(4 * size_t(w), 0.f);
  float *v1 = vs.data(), *v2 = v1 + w, *v3 = v2 + w, *v4 = v3 + w;
  const int cy0 = t.y0 - t.ry0;
  int hi = std::max(0, cy0 - r), lo = hi;
  const float min_var = static_cast<float>(options_.min_std * options_.min_std);
  for (int y = 0; y < t.h; ++y) {
    const int want_hi = std::min(rh, cy0 + y + r + 1), want_lo = std::max(0, cy0 + y - r);
    for (; hi < want_hi; ++hi)
      for (int x = 0; x < w; ++x) {
        const size_t o = size_t(hi) * w + x;
        v1[x] += h1[o]; v2[x] += h2[o]; v3[x] += h3[o]; v4[x] += h4[o];
      }
    for (; lo < want_lo; ++lo)
      for (int x = 0; x < w; ++x) {
        const size_t o = size_t(lo) * w + x;
        v1[x] -= h1[o]; v2[x] -= h2[o]; v3[x] -= h3[o]; v4[x] -= h4[o];
      }
    const float* n = n_.Row(t.y0 + y) + t.x0;
    const float* sr = sum_.Row(t.y0 + y) + t.x0;
    const float* dr = dev2_.Row(t.y0 + y) + t.x0;
    float* o = out + size_t(y) * w;
    for (int x = 0; x < w; ++x) {
      const float inv_n = 1.f / n[x];
      const float dq = v2[x] - v1[x] * v1[x] * inv_n;
      const float cov = v3[x] - sr[x] * v1[x] * inv_n;
      const bool ok = v4[x] < 0.5f && dr[x] > 0 && dq > min_var * n[x];
      const float s = cov / std::sqrt(std::max(dr[x] * dq, 1e-20f));
      o[x] = ok ? std::clamp(s, -1.f, 1.f) : std::numeric_limits<float>::quiet_NaN();
    }
  }
}

}  // namespace dimkit::matching
