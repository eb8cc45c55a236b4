// The fast paths of the learned similarities against the plain ones (sampled planes, then
// Compute): cosine on int8 vectors within 0.02, the MLP on fp16 projections within 2e-3, and
// a whole plane sweep with and without them. Each tolerance is shown to be tight: a half-pixel
// error in the fast path's positions exceeds it (so the comparisons can fail).
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "matching/learned.h"
#include "matching/learned_kernels.h"
#include "matching/sweep.h"

namespace dimkit::matching {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kCosineTolerance = 0.02f;  // int8 rounding of unit vectors, 64-d
constexpr float kMlpTolerance = 2e-3f;     // fp16 storage of the projected query half

// Feature images that vary smoothly (as a network's do) plus noise: interpolation between
// neighbours then matters, as on real features.
std::shared_ptr<PlanarImage> SmoothFeatures(int W, int H, int C, uint32_t seed, bool unit) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  auto f = std::make_shared<PlanarImage>(PlanarImage{W, H, C, std::vector<float>(size_t(C) * W * H)});
  std::vector<float> a(C), b(C), p(C);
  for (int c = 0; c < C; ++c) a[c] = 0.05f + 0.3f * std::abs(g(rng)), b[c] = 0.05f + 0.3f * std::abs(g(rng)), p[c] = g(rng);
  for (int c = 0; c < C; ++c)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        f->data[(size_t(c) * H + y) * W + x] = std::sin(a[c] * x + p[c]) * std::cos(b[c] * y - p[c]) + 0.3f * g(rng);
  if (unit) NormalizeFeatures(f.get());
  return f;
}

// Positions over the region: a random affine warp that leaves the query in places (outside
// samples), with some NaNs (failed projections) and exact pixel centres (integer shifts).
void Positions(const TileRegion& t, uint32_t seed, std::vector<float>* mu, std::vector<float>* mv) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  const float a = 1 + 0.1f * u(rng), b = 0.1f * u(rng), c = 0.1f * u(rng), d = 1 + 0.1f * u(rng);
  const float e = 6 * u(rng), f = 6 * u(rng);
  const size_t rn = size_t(t.rw) * t.rh;
  mu->resize(rn);
  mv->resize(rn);
  for (int y = 0; y < t.rh; ++y)
    for (int x = 0; x < t.rw; ++x) {
      const size_t i = size_t(y) * t.rw + x;
      const float X = float(t.rx0 + x), Y = float(t.ry0 + y);
      (*mu)[i] = a * X + b * Y + e;
      (*mv)[i] = c * X + d * Y + f;
      if (i % 37 == 5) (*mu)[i] = kNaN;
      if (i % 23 == 3) (*mu)[i] = std::round((*mu)[i]), (*mv)[i] = std::round((*mv)[i]);
    }
}

TileRegion Tile(int x0, int y0, int w, int h, int W, int H) {
  TileRegion t;
  t.x0 = x0, t.y0 = y0, t.w = std::min(w, W - x0), t.h = std::min(h, H - y0);
  t.rx0 = t.x0, t.ry0 = t.y0, t.rw = t.w, t.rh = t.h;  // margin 0
  return t;
}

// The plain path: SampleBilinear's planes, then Compute.
std::vector<float> Plain(const PairSimilarity& s, const TileRegion& t, const std::vector<float>& mu,
                         const std::vector<float>& mv) {
  const PlanarImage& src = s.QuerySource();
  const size_t rn = size_t(t.rw) * t.rh;
  std::vector<float> samples(rn * src.channels), out(size_t(t.w) * t.h);
  std::vector<uint8_t> valid(rn);
  SampleBilinear(src, mu.data(), mv.data(), rn, samples.data(), valid.data());
  s.Compute(t, samples.data(), valid.data(), out.data());
  return out;
}

std::vector<float> Fast(const PairSimilarity& s, const TileRegion& t, const std::vector<float>& mu,
                        const std::vector<float>& mv) {
  std::vector<float> out(size_t(t.w) * t.h, -7.f);
  EXPECT_TRUE(s.ComputeWarped(t, mu.data(), mv.data(), out.data()));
  return out;
}

// Largest difference; -1 when one is NaN and the other not.
float MaxDifference(const std::vector<float>& a, const std::vector<float>& b, int* compared) {
  float worst = 0;
  *compared = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) != std::isnan(b[i])) return -1;
    if (std::isnan(a[i])) continue;
    worst = std::max(worst, std::abs(a[i] - b[i]));
    ++*compared;
  }
  return worst;
}

TEST(QuantizedFeatures, GramEntriesAreTheNeighboursDotProducts) {
  const int W = 7, H = 5, C = 20;  // 20 channels: stride 32, padding zero
  auto f = SmoothFeatures(W, H, C, 3, true);
  f->data[2 * W + 3] = kNaN;  // channel 0 of pixel (3, 2)
  const QuantizedFeatures q = QuantizedFeatures::FromPlanar(*f);
  ASSERT_EQ(q.stride, 32);
  EXPECT_EQ(q.ok[2 * W + 3], 0);
  auto dot = [&](int x0, int y0, int x1, int y1) {
    float s = 0;
    for (int c = 0; c < q.stride; ++c) s += float(q.q[(size_t(y0) * W + x0) * q.stride + c]) * q.q[(size_t(y1) * W + x1) * q.stride + c];
    return s;
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int xr = std::min(x + 1, W - 1), yd = std::min(y + 1, H - 1);
      const float* g = q.gram.data() + 5 * (size_t(y) * W + x);
      EXPECT_EQ(g[0], dot(x, y, x, y));
      EXPECT_EQ(g[1], dot(x, y, xr, y));
      EXPECT_EQ(g[2], dot(x, y, x, yd));
      EXPECT_EQ(g[3], dot(x, y, xr, yd));
      EXPECT_EQ(g[4], dot(xr, y, x, yd));
      for (int c = 0; c < C; ++c)  // round(127 f) of a unit vector's components
        if (q.ok[size_t(y) * W + x])
          EXPECT_NEAR(q.q[(size_t(y) * W + x) * q.stride + c], 127 * f->data[(size_t(c) * H + y) * W + x], 0.5001);
    }
}

// A zero feature vector (the light head's output where its ReLU layer is all off; dimkit-small
// v3 has such pixels on venus): as a reference pixel it is similar to nothing (0), as a query
// sample it has no direction (NaN), on both paths.
TEST(CosineSimilarity, ZeroVectorsAgreeOnBothPaths) {
  const int W = 20, H = 12, C = 32;
  auto r = SmoothFeatures(W, H, C, 5, true), q = SmoothFeatures(W, H, C, 6, true);
  for (int c = 0; c < C; ++c) r->data[(size_t(c) * H + 4) * W + 7] = 0.f;
  for (int c = 0; c < C; ++c) q->data[(size_t(c) * H + 8) * W + 3] = 0.f;
  const CosineSimilarity s(r, q);
  const TileRegion t = Tile(0, 0, W, H, W, H);
  std::vector<float> mu(size_t(W) * H), mv(mu.size());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) mu[size_t(y) * W + x] = float(x), mv[size_t(y) * W + x] = float(y);  // centres
  const std::vector<float> plain = Plain(s, t, mu, mv), fast = Fast(s, t, mu, mv);
  EXPECT_EQ(plain[4 * W + 7], 0.f);
  EXPECT_EQ(fast[4 * W + 7], 0.f);
  EXPECT_TRUE(std::isnan(plain[8 * W + 3]));
  EXPECT_TRUE(std::isnan(fast[8 * W + 3]));
  int compared = 0;
  EXPECT_GE(MaxDifference(plain, fast, &compared), 0.f);  // no NaN on one side only
  EXPECT_EQ(compared, W * H - 1);
}

TEST(CosineSimilarity, FastPathEqualsThePlainOneWithinTheInt8Tolerance) {
  const int W = 61, H = 47, C = 64;
  auto r = SmoothFeatures(W, H, C, 1, true), q = SmoothFeatures(W, H, C, 2, true);
  // Missing features (a prior's): the plain path gives NaN for every cell touching them.
  for (int c = 0; c < C; ++c) q->data[(size_t(c) * H + 20) * W + 30] = kNaN;
  for (int c = 0; c < C; ++c) r->data[(size_t(c) * H + 10) * W + 12] = kNaN;
  const CosineSimilarity s(r, q);
  int compared_total = 0;
  double sum = 0;
  for (int ty = 0; ty < H; ty += 16)
    for (int tx = 0; tx < W; tx += 16) {
      TileRegion t = Tile(tx, ty, 16, 16, W, H);
      std::vector<uint8_t> needed(size_t(t.w) * t.h);
      for (size_t i = 0; i < needed.size(); ++i) needed[i] = (i * 7 + tx) % 5 != 0;
      if (tx == 16) t.needed = needed.data();
      std::vector<float> mu, mv;
      Positions(t, uint32_t(tx * 131 + ty), &mu, &mv);
      std::vector<float> plain = Plain(s, t, mu, mv);
      if (t.needed)
        for (size_t i = 0; i < plain.size(); ++i)
          if (!needed[i]) plain[i] = kNaN;  // not stored: the fast path skips them
      const std::vector<float> fast = Fast(s, t, mu, mv);
      int compared = 0;
      const float worst = MaxDifference(plain, fast, &compared);
      ASSERT_GE(worst, 0) << "NaN in one path only, tile " << tx << "," << ty;
      EXPECT_LT(worst, kCosineTolerance) << "tile " << tx << "," << ty;
      for (size_t i = 0; i < plain.size(); ++i)
        if (!std::isnan(plain[i])) sum += std::abs(plain[i] - fast[i]);
      compared_total += compared;
      // The scalar twin gives exactly the AVX2 kernel's results.
      const QuantizedFeatures qr = QuantizedFeatures::FromPlanar(*r), qq = QuantizedFeatures::FromPlanar(*q);
      for (int y = 0; y < t.h; ++y) {
        std::vector<float> a(t.w), b(t.w);
        CosineWarpedRow(qr, t.x0, t.y0 + y, t.w, qq, mu.data() + size_t(y) * t.rw, mv.data() + size_t(y) * t.rw, a.data());
        CosineWarpedRowScalar(qr, t.x0, t.y0 + y, t.w, qq, mu.data() + size_t(y) * t.rw, mv.data() + size_t(y) * t.rw,
                              b.data());
        for (int x = 0; x < t.w; ++x)
          if (!(std::isnan(a[x]) && std::isnan(b[x]))) ASSERT_EQ(a[x], b[x]);
      }
    }
  EXPECT_GT(compared_total, W * H / 2);
  EXPECT_LT(sum / compared_total, 0.004);  // mean |difference|
}

TEST(CosineSimilarity, HalfAPixelOffExceedsTheTolerance) {
  // The comparison above can fail: positions off by half a pixel differ by more than it.
  const int W = 40, H = 30, C = 64;
  auto r = SmoothFeatures(W, H, C, 5, true), q = SmoothFeatures(W, H, C, 5, true);
  const CosineSimilarity s(r, q);
  const TileRegion t = Tile(0, 0, W, H, W, H);
  std::vector<float> mu, mv;
  Positions(t, 9, &mu, &mv);
  std::vector<float> off_u = mu;
  for (float& u : off_u) u += 0.5f;
  const std::vector<float> plain = Plain(s, t, mu, mv), fast = Fast(s, t, off_u, mv);
  float worst = 0;
  for (size_t i = 0; i < plain.size(); ++i)
    if (!std::isnan(plain[i]) && !std::isnan(fast[i])) worst = std::max(worst, std::abs(plain[i] - fast[i]));
  EXPECT_GT(worst, 5 * kCosineTolerance);
}

std::shared_ptr<const DecisionMlp> RandomMlp(int C, std::vector<int> widths, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  std::vector<DecisionMlp::Layer> layers;
  int in = 2 * C;
  for (int out : widths) {
    DecisionMlp::Layer l;
    l.in = in, l.out = out;
    for (int i = 0; i < in * out; ++i) l.w.push_back(g(rng) / std::sqrt(float(in)));
    for (int i = 0; i < out; ++i) l.b.push_back(0.1f * g(rng));
    layers.push_back(l);
    in = out;
  }
  return std::make_shared<const DecisionMlp>(layers, C);
}

TEST(DenseForward, BlockedKernelEqualsTheScalarOne) {
  std::mt19937 rng(4);
  std::normal_distribution<float> g(0.f, 1.f);
  for (int in : {5, 64, 130})
    for (int out : {1, 16, 40, 128})
      for (int n : {1, 5, 6, 97, 200}) {
        DenseLayerT l;
        l.in = in, l.out = out, l.out_stride = (out + 15) / 16 * 16;
        l.wt.assign(size_t(in) * l.out_stride, 0.f);
        l.b.assign(l.out_stride, 0.f);
        for (int k = 0; k < in; ++k)
          for (int m = 0; m < out; ++m) l.wt[size_t(k) * l.out_stride + m] = g(rng);
        for (int m = 0; m < out; ++m) l.b[m] = g(rng);
        const int ld = in + 3;
        std::vector<float> x(size_t(n) * ld);
        for (float& v : x) v = g(rng);
        std::vector<float> a(size_t(n) * l.out_stride), b(a.size());
        for (bool relu : {false, true}) {
          DenseForward(l, x.data(), ld, n, relu, a.data());
          DenseForwardScalar(l, x.data(), ld, n, relu, b.data());
          for (size_t i = 0; i < a.size(); ++i)
            ASSERT_NEAR(a[i], b[i], 1e-4f * (1 + std::abs(b[i]))) << in << " " << out << " " << n;
          // And against the definition.
          for (int c = 0; c < n; c += 7)
            for (int m = 0; m < out; ++m) {
              double s = l.b[m];
              for (int k = 0; k < in; ++k) s += double(x[size_t(c) * ld + k]) * l.wt[size_t(k) * l.out_stride + m];
              if (relu) s = std::max(s, 0.0);
              ASSERT_NEAR(a[size_t(c) * l.out_stride + m], s, 1e-4 * (1 + std::abs(s)));
            }
        }
      }
}

TEST(Half, RoundTripsEveryHalfAndRoundsToNearestEven) {
  for (uint32_t h = 0; h < 0x10000u; ++h) {
    const float f = HalfToFloat(uint16_t(h));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(f))));
      continue;
    }
    ASSERT_EQ(FloatToHalf(f), uint16_t(h)) << h;
  }
  EXPECT_EQ(HalfToFloat(FloatToHalf(1.f + 1.f / 2048)), 1.f);                 // tie to even
  EXPECT_EQ(HalfToFloat(FloatToHalf(1.f + 3.f / 2048)), 1.f + 2.f / 1024);   // tie to even (up)
  EXPECT_EQ(HalfToFloat(FloatToHalf(65504.f)), 65504.f);
  EXPECT_TRUE(std::isinf(HalfToFloat(FloatToHalf(70000.f))));
  EXPECT_EQ(HalfToFloat(FloatToHalf(1e-9f)), 0.f);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1000, 1000);
  for (int i = 0; i < 100000; ++i) {
    const float f = u(rng);
    EXPECT_LE(std::abs(HalfToFloat(FloatToHalf(f)) - f), std::abs(f) * (1.f / 2048) * 1.0001f);
  }
}

TEST(MlpSimilarity, FastPathEqualsThePlainOneWithinTheFp16Tolerance) {
  const int W = 45, H = 38, C = 24;
  const auto mlp = RandomMlp(C, {40, 20, 1}, 11);  // padded strides 48 and 32
  auto r = SmoothFeatures(W, H, C, 7, false), q = SmoothFeatures(W, H, C, 8, false);
  for (int c = 0; c < C; ++c) q->data[(size_t(c) * H + 11) * W + 9] = kNaN;
  r->data[(size_t(3) * H + 30) * W + 40] = kNaN;
  const MlpSimilarity s(mlp, r, q);
  int compared_total = 0;
  for (int pass = 0; pass < 2; ++pass)  // the second pass reads the tile cache
    for (int ty = 0; ty < H; ty += 16)
      for (int tx = 0; tx < W; tx += 16) {
        TileRegion t = Tile(tx, ty, 16, 16, W, H);
        std::vector<uint8_t> needed(size_t(t.w) * t.h);
        for (size_t i = 0; i < needed.size(); ++i) needed[i] = (i * 5 + ty) % 4 != 0;
        t.needed = needed.data();
        std::vector<float> mu, mv;
        Positions(t, uint32_t(tx * 17 + ty + pass), &mu, &mv);
        const std::vector<float> plain = Plain(s, t, mu, mv), fast = Fast(s, t, mu, mv);
        int compared = 0;
        const float worst = MaxDifference(plain, fast, &compared);
        ASSERT_GE(worst, 0) << "NaN in one path only, tile " << tx << "," << ty;
        EXPECT_LT(worst, kMlpTolerance) << "tile " << tx << "," << ty;
        compared_total += compared;
        // Half a pixel off is caught.
        std::vector<float> off_u = mu;
        for (float& u : off_u) u += 0.5f;
        const std::vector<float> off = Fast(s, t, off_u, mv);
        float off_worst = 0;
        for (size_t i = 0; i < off.size(); ++i)
          if (!std::isnan(plain[i]) && !std::isnan(off[i])) off_worst = std::max(off_worst, std::abs(plain[i] - off[i]));
        if (compared > 50) EXPECT_GT(off_worst, 5 * kMlpTolerance);
      }
  EXPECT_GT(compared_total, W * H);
}

// A whole sweep, fast paths on and off: every stored cost equal within the similarities'
// tolerance (costs are (1 - S) / 2 for cosine, 1 - S for the MLP, quantised).
TEST(PlaneSweep, FastPathsGiveThePlainVolumeWithinTolerance) {
  const int W = 70, H = 50, C = 32;
  auto r = SmoothFeatures(W, H, C, 21, true);
  std::vector<std::shared_ptr<PlanarImage>> qs = {SmoothFeatures(W, H, C, 22, true), SmoothFeatures(W, H, C, 23, true)};
  const auto mlp = RandomMlp(C, {48, 32, 1}, 3);
  auto ru = std::make_shared<PlanarImage>(*r);  // MLP features need not be unit
  Hypotheses hyps;
  hyps.kind = Hypotheses::Kind::kDisparity;
  hyps.first = 0;
  hyps.step = 0.75;  // fractional and whole disparities
  hyps.count = 12;
  const PairWarp warp = PairWarp::Shift();
  for (int kind = 0; kind < 2; ++kind) {
    std::vector<std::unique_ptr<PairSimilarity>> sims;
    for (auto& q : qs) {
      if (kind == 0) sims.push_back(std::make_unique<CosineSimilarity>(r, q));
      else sims.push_back(std::make_unique<MlpSimilarity>(mlp, ru, q));
    }
    std::vector<SweepQuery> queries;
    for (auto& s : sims) queries.push_back({s.get(), &warp});
    SweepOptions o;
    o.tile = 16;
    auto volume = [&](bool fast) {
      Envelope e = Envelope::Full(W, H, hyps.count);
      for (int y = 0; y < H; ++y)  // a narrower envelope on some pixels
        for (int x = 0; x < W; ++x)
          if ((x + y) % 3 == 0) e.begin.At(x, y) = 2, e.count.At(x, y) = 7;
      o.fast_paths = fast;
      return PlaneSweep(W, H, queries, hyps, std::move(e), o);
    };
    const CostVolume plain = volume(false), fast = volume(true);
    const double tolerance = kind == 0 ? kCosineTolerance / 2 : kMlpTolerance;
    double worst = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        for (int d = 0; d < plain.Count(x, y); ++d)
          worst = std::max(worst, std::abs(double(plain.Cell(x, y)[d]) - fast.Cell(x, y)[d]) / kCostScale);
    EXPECT_LT(worst, tolerance + 1.0 / kCostScale) << (kind == 0 ? "cosine" : "mlp");
    EXPECT_GT(worst, 0) << "the fast path was not taken";
  }
}

}  // namespace
}  // namespace dimkit::matching
