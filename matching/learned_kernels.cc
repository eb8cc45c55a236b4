#include "matching/learned_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/error.h"

namespace dimkit::matching {

namespace {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define DIMKIT_HAVE_AVX2_KERNELS 1
const bool kAvx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                   __builtin_cpu_supports("f16c");
#endif

int32_t DotI8(const int8_t* a, const int8_t* b, int n) {
  int32_t s = 0;
  for (int i = 0; i < n; ++i) s += int32_t(a[i]) * b[i];
  return s;
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Where a position samples: the same bounds, clamping and weights as SampleBilinear.
struct Tap {
  bool ok;
  int o00, o01, o10, o11;  // pixel indices of the four neighbours
  float w00, w01, w10, w11;
};

inline Tap TapAt(float u, float v, int W, int H) {
  Tap t;
  t.ok = (u >= 0.f) & (u <= float(W - 1)) & (v >= 0.f) & (v <= float(H - 1));
  if (!t.ok) return t;
  const int ix = std::min(static_cast<int>(u), std::max(0, W - 2));
  const int iy = std::min(static_cast<int>(v), std::max(0, H - 2));
  const float fx = u - ix, fy = v - iy;
  const int dx = W > 1 ? 1 : 0, dy = H > 1 ? W : 0;
  t.o00 = iy * W + ix;
  t.o01 = t.o00 + dx;
  t.o10 = t.o00 + dy;
  t.o11 = t.o10 + dx;
  t.w00 = (1 - fx) * (1 - fy);
  t.w01 = fx * (1 - fy);
  t.w10 = (1 - fx) * fy;
  t.w11 = fx * fy;
  return t;
}

// The cosine from the four integer dot products with the reference (d) and the Gram entries.
inline float CosineFromDots(const Tap& t, const float* d, const float* g00, const float* g01,
                            const float* g10, const float* g11, float ref_norm2) {
  const float dot = t.w00 * d[0] + t.w01 * d[1] + t.w10 * d[2] + t.w11 * d[3];
  const float nq = t.w00 * t.w00 * g00[0] + t.w01 * t.w01 * g01[0] + t.w10 * t.w10 * g10[0] +
                   t.w11 * t.w11 * g11[0] +
                   2 * (t.w00 * t.w01 * g00[1] + t.w00 * t.w10 * g00[2] + t.w00 * t.w11 * g00[3] +
                        t.w01 * t.w10 * g00[4] + t.w01 * t.w11 * g01[2] + t.w10 * t.w11 * g10[1]);
  if (!(nq > 0)) return kNaN;
  // A zero reference vector (a pixel whose ReLU head is all off: the light head then outputs an
  // exact 0) is similar to nothing, 0, as in CosineSimilarity::Compute (its dot products are 0).
  if (!(ref_norm2 > 0)) return 0.f;
  return std::clamp(dot / std::sqrt(nq * ref_norm2), -1.f, 1.f);
}

}  // namespace

QuantizedFeatures QuantizedFeatures::FromPlanar(const PlanarImage& f) {
  QuantizedFeatures r;
  r.width = f.width;
  r.height = f.height;
  r.channels = f.channels;
  r.stride = (f.channels + 15) / 16 * 16;
  const size_t plane = size_t(f.width) * f.height;
  r.q.assign(plane * r.stride, 0);
  r.ok.assign(plane, 1);
  for (int c = 0; c < f.channels; ++c) {
    const float* p = f.Channel(c);
    for (size_t i = 0; i < plane; ++i) {
      const float v = p[i];
      if (!std::isfinite(v)) {
        r.ok[i] = 0;
        continue;
      }
      // Unit vectors: |v| <= 1; the clamp only guards rounding of almost-unit ones.
      r.q[i * r.stride + c] = static_cast<int8_t>(std::lrint(std::clamp(v * 127.f, -127.f, 127.f)));
    }
  }
  for (size_t i = 0; i < plane; ++i)
    if (!r.ok[i]) std::fill_n(r.q.data() + i * r.stride, r.stride, 0);
  r.gram.assign(plane * 5, 0.f);
  const int W = f.width, H = f.height;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      const size_t ri = size_t(y) * W + std::min(x + 1, W - 1);
      const size_t di = size_t(std::min(y + 1, H - 1)) * W + x;
      const size_t rdi = size_t(std::min(y + 1, H - 1)) * W + std::min(x + 1, W - 1);
      const int8_t* p = r.q.data() + i * r.stride;
      float* g = r.gram.data() + i * 5;
      g[0] = float(DotI8(p, p, r.stride));
      g[1] = float(DotI8(p, r.q.data() + ri * r.stride, r.stride));
      g[2] = float(DotI8(p, r.q.data() + di * r.stride, r.stride));
      g[3] = float(DotI8(p, r.q.data() + rdi * r.stride, r.stride));
      g[4] = float(DotI8(r.q.data() + ri * r.stride, r.q.data() + di * r.stride, r.stride));
    }
  return r;
}

void CosineWarpedRowScalar(const QuantizedFeatures& ref, int x0, int y, int n,
                           const QuantizedFeatures& query, const float* mu, const float* mv,
                           float* out) {
  const int W = query.width, H = query.height, S = query.stride;
  for (int i = 0; i < n; ++i) {
    const size_t ri = size_t(y) * ref.width + x0 + i;
    const Tap t = TapAt(mu[i], mv[i], W, H);
    if (!t.ok || !ref.ok[ri] || !query.ok[t.o00] || !query.ok[t.o01] || !query.ok[t.o10] ||
        !query.ok[t.o11]) {
      out[i] = kNaN;
      continue;
    }
    const int8_t* r = ref.q.data() + ri * S;
    const float d[4] = {float(DotI8(r, query.q.data() + size_t(t.o00) * S, S)),
                        float(DotI8(r, query.q.data() + size_t(t.o01) * S, S)),
                        float(DotI8(r, query.q.data() + size_t(t.o10) * S, S)),
                        float(DotI8(r, query.q.data() + size_t(t.o11) * S, S))};
    const float* g = query.gram.data();
    out[i] = CosineFromDots(t, d, g + 5 * size_t(t.o00), g + 5 * size_t(t.o01), g + 5 * size_t(t.o10),
                            g + 5 * size_t(t.o11), ref.gram[5 * ri]);
  }
}

#ifdef DIMKIT_HAVE_AVX2_KERNELS
namespace {

// The four dot products <r, q_k> of 16k int8 channels: widen to int16, multiply-add pairs into
// int32 lanes, then one horizontal reduction for all four. Integer arithmetic: exact, so equal
// to DotI8.
__attribute__((target("avx2,fma"))) inline void FourDots(const int8_t* r, const int8_t* q0,
                                                         const int8_t* q1, const int8_t* q2,
                                                         const int8_t* q3, int S, float* d) {
  __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0;
  for (int c = 0; c < S; c += 16) {
    const __m256i rv = _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r + c)));
    a0 = _mm256_add_epi32(a0, _mm256_madd_epi16(rv, _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q0 + c)))));
    a1 = _mm256_add_epi32(a1, _mm256_madd_epi16(rv, _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q1 + c)))));
    a2 = _mm256_add_epi32(a2, _mm256_madd_epi16(rv, _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q2 + c)))));
    a3 = _mm256_add_epi32(a3, _mm256_madd_epi16(rv, _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q3 + c)))));
  }
  const __m256i s = _mm256_hadd_epi32(_mm256_hadd_epi32(a0, a1), _mm256_hadd_epi32(a2, a3));
  const __m128i t = _mm_add_epi32(_mm256_castsi256_si128(s), _mm256_extracti128_si256(s, 1));
  _mm_storeu_ps(d, _mm_cvtepi32_ps(t));
}

__attribute__((target("avx2,fma"))) inline float OneDot(const int8_t* r, const int8_t* q, int S) {
  __m256i a = _mm256_setzero_si256();
  for (int c = 0; c < S; c += 16)
    a = _mm256_add_epi32(a, _mm256_madd_epi16(_mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r + c))),
                                              _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q + c)))));
  const __m128i h = _mm_add_epi32(_mm256_castsi256_si128(a), _mm256_extracti128_si256(a, 1));
  const __m128i h2 = _mm_add_epi32(h, _mm_shuffle_epi32(h, 0x4e));
  return float(_mm_cvtsi128_si32(_mm_add_epi32(h2, _mm_shuffle_epi32(h2, 0xb1))));
}

__attribute__((target("avx2,fma"))) void CosineWarpedRowAvx2(const QuantizedFeatures& ref, int x0,
                                                             int y, int n, const QuantizedFeatures& query,
                                                             const float* mu, const float* mv, float* out) {
  const int W = query.width, H = query.height, S = query.stride;
  const int8_t* q = query.q.data();
  const float* g = query.gram.data();
  for (int i = 0; i < n; ++i) {
    const size_t ri = size_t(y) * ref.width + x0 + i;
    const Tap t = TapAt(mu[i], mv[i], W, H);
    if (!t.ok || !ref.ok[ri] || !(query.ok[t.o00] & query.ok[t.o01] & query.ok[t.o10] & query.ok[t.o11])) {
      out[i] = kNaN;
      continue;
    }
    float d[4] = {0, 0, 0, 0};
    if (t.w01 == 0.f && t.w10 == 0.f && t.w11 == 0.f) {
      // A pixel centre (a rectified pair at a whole disparity): one dot product, not four.
      d[0] = OneDot(ref.q.data() + ri * S, q + size_t(t.o00) * S, S);
    } else {
      FourDots(ref.q.data() + ri * S, q + size_t(t.o00) * S, q + size_t(t.o01) * S, q + size_t(t.o10) * S,
               q + size_t(t.o11) * S, S, d);
    }
    out[i] = CosineFromDots(t, d, g + 5 * size_t(t.o00), g + 5 * size_t(t.o01), g + 5 * size_t(t.o10),
                            g + 5 * size_t(t.o11), ref.gram[5 * ri]);
  }
}

}  // namespace
#endif

void CosineWarpedRow(const QuantizedFeatures& ref, int x0, int y, int n, const QuantizedFeatures& query,
                     const float* mu, const float* mv, float* out) {
  DIMKIT_CHECK(ref.stride == query.stride && x0 >= 0 && x0 + n <= ref.width && y >= 0 && y < ref.height);
#ifdef DIMKIT_HAVE_AVX2_KERNELS
  if (kAvx2) return CosineWarpedRowAvx2(ref, x0, y, n, query, mu, mv, out);
#endif
  CosineWarpedRowScalar(ref, x0, y, n, query, mu, mv, out);
}

// ---- Dense layers --------------------------------------------------------------------------

void DenseForwardScalar(const DenseLayerT& l, const float* in, int in_stride, int n, bool relu, float* out) {
  for (int c = 0; c < n; ++c) {
    const float* x = in + size_t(c) * in_stride;
    float* o = out + size_t(c) * l.out_stride;
    for (int m = 0; m < l.out_stride; ++m) o[m] = l.b[m];
    for (int k = 0; k < l.in; ++k) {
      const float xk = x[k];
      const float* w = l.wt.data() + size_t(k) * l.out_stride;
      for (int m = 0; m < l.out_stride; ++m) o[m] += xk * w[m];
    }
    if (relu)
      for (int m = 0; m < l.out_stride; ++m) o[m] = std::max(o[m], 0.f);
  }
}

#ifdef DIMKIT_HAVE_AVX2_KERNELS
namespace {

// 6 cells x 16 outputs in 12 accumulators: per input k, two loads of W^T's row and six
// broadcasts feed 12 FMAs (FMA-bound, the classic register block of AVX2 GEMMs).
template <int kCells>
__attribute__((target("avx2,fma"))) inline void DenseBlock(const DenseLayerT& l, const float* in, int in_stride,
                                                           int c0, int m, bool relu, float* out) {
  __m256 acc[kCells][2];
  const __m256 b0 = _mm256_loadu_ps(l.b.data() + m), b1 = _mm256_loadu_ps(l.b.data() + m + 8);
  for (int c = 0; c < kCells; ++c) acc[c][0] = b0, acc[c][1] = b1;
  const float* x = in + size_t(c0) * in_stride;
  const float* w = l.wt.data() + m;
  for (int k = 0; k < l.in; ++k, w += l.out_stride) {
    const __m256 w0 = _mm256_loadu_ps(w), w1 = _mm256_loadu_ps(w + 8);
    for (int c = 0; c < kCells; ++c) {
      const __m256 xv = _mm256_broadcast_ss(x + size_t(c) * in_stride + k);
      acc[c][0] = _mm256_fmadd_ps(xv, w0, acc[c][0]);
      acc[c][1] = _mm256_fmadd_ps(xv, w1, acc[c][1]);
    }
  }
  const __m256 zero = _mm256_setzero_ps();
  for (int c = 0; c < kCells; ++c) {
    float* o = out + size_t(c0 + c) * l.out_stride + m;
    _mm256_storeu_ps(o, relu ? _mm256_max_ps(acc[c][0], zero) : acc[c][0]);
    _mm256_storeu_ps(o + 8, relu ? _mm256_max_ps(acc[c][1], zero) : acc[c][1]);
  }
}

__attribute__((target("avx2,fma"))) void DenseForwardAvx2(const DenseLayerT& l, const float* in, int in_stride,
                                                          int n, bool relu, float* out) {
  // Blocks of 96 cells (their inputs, 96 x 128 floats, stay in L1/L2 while every 16 outputs
  // of W^T stream past them).
  for (int c0 = 0; c0 < n; c0 += 96) {
    const int c1 = std::min(n, c0 + 96);
    for (int m = 0; m < l.out_stride; m += 16) {
      int c = c0;
      for (; c + 6 <= c1; c += 6) DenseBlock<6>(l, in, in_stride, c, m, relu, out);
      for (; c < c1; ++c) DenseBlock<1>(l, in, in_stride, c, m, relu, out);
    }
  }
}

}  // namespace
#endif

void DenseForward(const DenseLayerT& l, const float* in, int in_stride, int n, bool relu, float* out) {
  DIMKIT_CHECK(l.out_stride % 16 == 0 && in_stride >= l.in);
#ifdef DIMKIT_HAVE_AVX2_KERNELS
  if (kAvx2) return DenseForwardAvx2(l, in, in_stride, n, relu, out);
#endif
  DenseForwardScalar(l, in, in_stride, n, relu, out);
}

// ---- Half floats ---------------------------------------------------------------------------

uint16_t FloatToHalf(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  x &= 0x7fffffffu;
  if (x >= 0x7f800000u) return uint16_t(sign | 0x7c00u | (x > 0x7f800000u ? 0x200u : 0u));  // inf / NaN
  if (x >= 0x477ff000u) return uint16_t(sign | 0x7c00u);  // rounds beyond 65504: inf
  if (x < 0x38800000u) {  // subnormal half (or zero): shift the mantissa with rounding
    if (x < 0x33000000u) return uint16_t(sign);
    const uint32_t e = x >> 23, m = (x & 0x7fffffu) | 0x800000u;
    const int shift = int(126 - e);  // value = m 2^(e - 150) = h 2^-24
    uint32_t h = m >> shift;
    const uint32_t rem = m & ((1u << shift) - 1), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (h & 1u))) ++h;
    return uint16_t(sign | h);
  }
  uint32_t h = ((x - 0x38000000u) >> 13);
  const uint32_t rem = x & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1u))) ++h;
  return uint16_t(sign | h);
}

float HalfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
  uint32_t x;
  if (e == 0) {
    if (m == 0) {
      x = sign;
    } else {  // subnormal: normalise
      int shift = 0;
      uint32_t mm = m;
      while (!(mm & 0x400u)) mm <<= 1, ++shift;
      x = sign | uint32_t(113 - shift) << 23 | (mm & 0x3ffu) << 13;
    }
  } else if (e == 31) {
    x = sign | 0x7f800000u | m << 13;
  } else {
    x = sign | (e + 112) << 23 | m << 13;
  }
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

// ---- Projected query samples ---------------------------------------------------------------

namespace {

void AddProjectedSamplesScalar(const ProjectedFeatures& p, const float* mu, const float* mv, int n, float* rows,
                               uint8_t* valid) {
  const int S = p.stride;
  for (int i = 0; i < n; ++i) {
    const Tap t = TapAt(mu[i], mv[i], p.width, p.height);
    valid[i] = t.ok && p.ok[t.o00] && p.ok[t.o01] && p.ok[t.o10] && p.ok[t.o11];
    if (!valid[i]) continue;
    const uint16_t *h00 = p.h.data() + size_t(t.o00) * S, *h01 = p.h.data() + size_t(t.o01) * S,
                   *h10 = p.h.data() + size_t(t.o10) * S, *h11 = p.h.data() + size_t(t.o11) * S;
    float* row = rows + size_t(i) * S;
    for (int k = 0; k < p.hidden; ++k)
      row[k] += t.w00 * HalfToFloat(h00[k]) + t.w01 * HalfToFloat(h01[k]) + t.w10 * HalfToFloat(h10[k]) +
                t.w11 * HalfToFloat(h11[k]);
  }
}

#ifdef DIMKIT_HAVE_AVX2_KERNELS
__attribute__((target("avx2,fma,f16c"))) inline __m256 LoadHalf8(const uint16_t* h) {
  return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(h)));
}

__attribute__((target("avx2,fma,f16c"))) void AddProjectedSamplesAvx2(const ProjectedFeatures& p, const float* mu,
                                                                      const float* mv, int n, float* rows,
                                                                      uint8_t* valid) {
  const int S = p.stride;
  for (int i = 0; i < n; ++i) {
    const Tap t = TapAt(mu[i], mv[i], p.width, p.height);
    valid[i] = t.ok && (p.ok[t.o00] & p.ok[t.o01] & p.ok[t.o10] & p.ok[t.o11]);
    if (!valid[i]) continue;
    const uint16_t *h00 = p.h.data() + size_t(t.o00) * S, *h01 = p.h.data() + size_t(t.o01) * S,
                   *h10 = p.h.data() + size_t(t.o10) * S, *h11 = p.h.data() + size_t(t.o11) * S;
    const __m256 w00 = _mm256_set1_ps(t.w00), w01 = _mm256_set1_ps(t.w01), w10 = _mm256_set1_ps(t.w10),
                 w11 = _mm256_set1_ps(t.w11);
    float* row = rows + size_t(i) * S;
    if (t.w01 == 0.f && t.w10 == 0.f && t.w11 == 0.f) {  // a pixel centre: one neighbour
      for (int k = 0; k < S; k += 8)
        _mm256_storeu_ps(row + k, _mm256_add_ps(_mm256_loadu_ps(row + k), LoadHalf8(h00 + k)));
      continue;
    }
    // The padding beyond `hidden` is zero in every image, so whole strides are blended.
    for (int k = 0; k < S; k += 8) {
      __m256 s = _mm256_mul_ps(w00, LoadHalf8(h00 + k));
      s = _mm256_fmadd_ps(w01, LoadHalf8(h01 + k), s);
      s = _mm256_fmadd_ps(w10, LoadHalf8(h10 + k), s);
      s = _mm256_fmadd_ps(w11, LoadHalf8(h11 + k), s);
      _mm256_storeu_ps(row + k, _mm256_add_ps(_mm256_loadu_ps(row + k), s));
    }
  }
}
#endif

}  // namespace

void AddProjectedSamples(const ProjectedFeatures& p, const float* mu, const float* mv, int n, float* rows,
                         uint8_t* valid) {
  DIMKIT_CHECK(p.stride % 16 == 0);
#ifdef DIMKIT_HAVE_AVX2_KERNELS
  if (kAvx2) return AddProjectedSamplesAvx2(p, mu, mv, n, rows, valid);
#endif
  AddProjectedSamplesScalar(p, mu, mv, n, rows, valid);
}

}  // namespace dimkit::matching
