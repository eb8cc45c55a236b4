// The plane sweep's kernels against naive implementations written from the definitions: NCC
// over clipped windows in double, mean and best-k over the queries, the quantised cost.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "matching/sweep.h"

namespace dimkit::matching {
namespace {

RasterF RandomImage(int w, int h, std::mt19937* rng) {
  std::uniform_real_distribution<float> u(0, 255);
  RasterF r(w, h);
  for (float& v : r.Vector()) v = u(*rng);
  return r;
}

// NCC of reference pixel (x, y) against the query shifted by d (sample at x' - d, bilinear),
// window clipped to the reference; NaN when a sample leaves the query or a window is flat.
double NaiveNcc(const RasterF& ref, const RasterF& q, int x, int y, double d, int r, double min_std) {
  double n = 0, sr = 0, sq = 0, srr = 0, sqq = 0, srq = 0;
  for (int yy = std::max(0, y - r); yy <= std::min(ref.Height() - 1, y + r); ++yy)
    for (int xx = std::max(0, x - r); xx <= std::min(ref.Width() - 1, x + r); ++xx) {
      const double u = xx - d;
      if (u < 0 || u > q.Width() - 1) return NAN;
      const int i = std::min(static_cast<int>(u), q.Width() - 2);
      const double f = u - i;
      const double qv = q.At(i, yy) * (1 - f) + q.At(i + 1, yy) * f, rv = ref.At(xx, yy);
      n += 1; sr += rv; sq += qv; srr += rv * rv; sqq += qv * qv; srq += rv * qv;
    }
  const double vr = srr - sr * sr / n, vq = sqq - sq * sq / n;
  if (vr / n < min_std * min_std || vq / n < min_std * min_std) return NAN;
  return (srq - sr * sq / n) / std::sqrt(vr * vq);
}

float NaiveAggregate(std::vector<float> s, Aggregation a, int k) {
  std::vector<float> v;
  for (float x : s)
    if (!std::isnan(x)) v.push_back(x);
  if (v.empty()) return NAN;
  std::sort(v.rbegin(), v.rend());
  const size_t take = a == Aggregation::kMean ? v.size() : std::min<size_t>(k, v.size());
  double sum = 0;
  for (size_t i = 0; i < take; ++i) sum += v[i];
  return static_cast<float>(sum / take);
}

TEST(Ncc, EqualsNaiveOnRandomTilesOfOddSizes) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    const int w = 13 + 7 * trial, h = 9 + 5 * trial;
    const RasterF ref = RandomImage(w, h, &rng), q = RandomImage(w, h, &rng);
    NccOptions o;
    o.radius = 1 + trial % 3;
    NccSimilarity ncc(ref, q, o);
    const double d = 0.37 * trial - 0.5;
    // A tile in the middle and one at the corner (clipped windows, samples leaving the query).
    for (int corner = 0; corner < 2; ++corner) {
      TileRegion t;
      t.x0 = corner ? 0 : w / 3; t.y0 = corner ? 0 : h / 4;
      t.w = std::min(11, w - t.x0); t.h = std::min(7, h - t.y0);
      t.rx0 = std::max(0, t.x0 - o.radius); t.ry0 = std::max(0, t.y0 - o.radius);
      t.rw = std::min(w, t.x0 + t.w + o.radius) - t.rx0; t.rh = std::min(h, t.y0 + t.h + o.radius) - t.ry0;
      std::vector<float> mu(t.rw * t.rh), mv(mu.size()), s(mu.size()), out(t.w * t.h);
      std::vector<uint8_t> valid(mu.size());
      PairWarp::Shift().Map(d, t.rx0, t.ry0, t.rw, t.rh, mu.data(), mv.data());
      SampleBilinear(ncc.QuerySource(), mu.data(), mv.data(), mu.size(), s.data(), valid.data());
      ncc.Compute(t, s.data(), valid.data(), out.data());
      int compared = 0;
      for (int y = 0; y < t.h; ++y)
        for (int x = 0; x < t.w; ++x) {
          const double want = NaiveNcc(ref, q, t.x0 + x, t.y0 + y, d, o.radius, o.min_std);
          const float got = out[y * t.w + x];
          ASSERT_EQ(std::isnan(want), std::isnan(got)) << "trial " << trial << " at " << x << "," << y;
          if (!std::isnan(want)) {
            EXPECT_NEAR(got, want, 1e-5);
            ++compared;
          }
        }
      EXPECT_GT(compared, 0);
    }
  }
}

TEST(Ncc, FlatWindowsGiveNoSimilarity) {
  RasterF ref(20, 10, 100.f), q(20, 10, 100.f);
  for (int x = 10; x < 20; ++x)
    for (int y = 0; y < 10; ++y) ref.At(x, y) = q.At(x, y) = float((x * 37 + y * 11) % 50);
  NccSimilarity ncc(ref, q, NccOptions{});
  TileRegion t{0, 0, 20, 10, 0, 0, 20, 10};
  std::vector<float> mu(200), mv(200), s(200), out(200);
  std::vector<uint8_t> valid(200);
  PairWarp::Shift().Map(0, 0, 0, 20, 10, mu.data(), mv.data());
  SampleBilinear(ncc.QuerySource(), mu.data(), mv.data(), 200, s.data(), valid.data());
  ncc.Compute(t, s.data(), valid.data(), out.data());
  EXPECT_TRUE(std::isnan(out[5 * 20 + 3]));          // flat reference and query
  EXPECT_NEAR(out[5 * 20 + 15], 1.0, 1e-5);           // textured, identical
}

TEST(Aggregation, MeanAndBestKEqualNaive) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int n = 1; n <= 7; ++n)
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<float> s(n);
      for (float& v : s) v = rng() % 4 == 0 ? NAN : u(rng);
      for (int k = 1; k <= 3; ++k)
        for (Aggregation a : {Aggregation::kMean, Aggregation::kBestK}) {
          const float want = NaiveAggregate(s, a, k), got = AggregateSimilarities(s.data(), n, a, k);
          ASSERT_EQ(std::isnan(want), std::isnan(got));
          if (!std::isnan(want)) {
            EXPECT_NEAR(got, want, 1e-6);
          }
        }
    }
}

// The whole sweep (tiles, envelope, several queries) against the naive NCC + aggregation.
TEST(PlaneSweep, VolumeEqualsNaiveOverAnEnvelope) {
  std::mt19937 rng(11);
  const int w = 45, h = 31, D = 9;
  const RasterF ref = RandomImage(w, h, &rng);
  std::vector<RasterF> qs = {RandomImage(w, h, &rng), RandomImage(w, h, &rng), RandomImage(w, h, &rng)};
  // Make query 0 the reference shifted by 3 px, so its similarities are not all noise.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) qs[0].At(x, y) = ref.At(std::min(w - 1, x + 3), y);
  NccOptions no;
  std::vector<std::unique_ptr<NccSimilarity>> sims;
  const PairWarp shift = PairWarp::Shift();
  std::vector<SweepQuery> sq;
  for (const RasterF& q : qs) sims.push_back(std::make_unique<NccSimilarity>(ref, q, no));
  for (auto& s : sims) sq.push_back({s.get(), &shift});
  Hypotheses hyp;
  hyp.kind = Hypotheses::Kind::kDisparity;
  hyp.first = -1;
  hyp.step = 0.75;
  hyp.count = D;
  Envelope env = Envelope::Full(w, h, D);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      env.begin.At(x, y) = (x * 7 + y * 3) % 4;
      env.count.At(x, y) = 1 + (x + 2 * y) % (D - env.begin.At(x, y));
    }
  for (Aggregation a : {Aggregation::kMean, Aggregation::kBestK}) {
    SweepOptions so;
    so.aggregation = a;
    so.best_k = 2;
    so.tile = 16;  // several tiles, ragged at the border
    SweepStats stats;
    const CostVolume v = PlaneSweep(w, h, sq, hyp, env, so, &stats);
    EXPECT_EQ(stats.volume_cells, env.Cells());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < v.Count(x, y); ++k) {
          const int d = v.Begin(x, y) + k;
          std::vector<float> s;
          for (const RasterF& q : qs) s.push_back(float(NaiveNcc(ref, q, x, y, hyp.Value(d), no.radius, no.min_std)));
          const float want = NaiveAggregate(s, a, 2);
          const int qwant = QuantiseCost(CostOf(want, PairSimilarity::Range::kSigned));
          // Quantisation of values equal to 1e-5 may round either way.
          ASSERT_LE(std::abs(int(v.Cell(x, y)[k]) - qwant), 1) << x << "," << y << " d " << d;
        }
  }
}

PlanarImage RandomPlanar(int w, int h, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  PlanarImage p{w, h, channels, {}};
  for (int i = 0; i < w * h * channels; ++i) p.data.push_back(float(rng() % 1792) / 7);
  return p;
}

TEST(PairWarp, IntegerShiftCopiesWhatBilinearSamplingGives) {
  const PlanarImage src = RandomPlanar(23, 11, 2, 9);
  const PairWarp shift = PairWarp::Shift();
  for (int d : {-30, -5, 0, 3, 22, 40}) {
    const int x0 = 2, y0 = -1, w = 19, h = 13;  // the region may leave the image
    std::vector<float> a(2 * w * h), b(2 * w * h), mu(w * h), mv(w * h);
    std::vector<uint8_t> va(w * h), vb(w * h);
    ASSERT_TRUE(shift.SampleIntegerShift(src, d, x0, y0, w, h, a.data(), va.data()));
    shift.Map(d, x0, y0, w, h, mu.data(), mv.data());
    SampleBilinear(src, mu.data(), mv.data(), w * h, b.data(), vb.data());
    EXPECT_EQ(va, vb) << "d " << d;
    // Equal up to rounding: bilinear weights of 0 and 1 reproduce a pixel to an ulp or so.
    for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-4) << "d " << d << " i " << i;
  }
  std::vector<float> a(4);
  std::vector<uint8_t> va(2);
  EXPECT_FALSE(shift.SampleIntegerShift(src, 0.5, 0, 0, 2, 1, a.data(), va.data()));
}

// The sampler (AVX2 gathers where the CPU has them, else the scalar loop; one pass of offsets
// for several channels) against a plain bilinear formula, positions inside, on the border,
// outside and NaN, counts not multiple of 8.
TEST(SampleBilinear, EqualsPlainBilinear) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> pos(-2, 18);
  for (int channels : {1, 3}) {
    const PlanarImage src = RandomPlanar(17, 13, channels, 21 + channels);
    const size_t plane = 17 * 13;
    for (int n : {1, 7, 8, 9, 31, 100}) {
      std::vector<float> mu(n), mv(n), out(size_t(n) * channels);
      std::vector<uint8_t> valid(n);
      for (int i = 0; i < n; ++i) {
        mu[i] = pos(rng);
        mv[i] = pos(rng) * 0.7f;
        if (i % 11 == 3) mu[i] = 16;  // the last column exactly
        if (i % 13 == 5) mv[i] = NAN;
      }
      SampleBilinear(src, mu.data(), mv.data(), n, out.data(), valid.data());
      for (int i = 0; i < n; ++i) {
        const bool inside = mu[i] >= 0 && mu[i] <= 16 && mv[i] >= 0 && mv[i] <= 12;
        ASSERT_EQ(valid[i], inside ? 1 : 0) << i;
        for (int c = 0; c < channels; ++c) {
          const float got = out[size_t(c) * n + i];
          if (!inside) {
            EXPECT_EQ(got, 0.f);
            continue;
          }
          const int x = std::min(int(mu[i]), 15), y = std::min(int(mv[i]), 11);
          const double fx = mu[i] - x, fy = mv[i] - y;
          auto at = [&](int a, int b) { return double(src.data[c * plane + b * 17 + a]); };
          const double want = (1 - fy) * ((1 - fx) * at(x, y) + fx * at(x + 1, y)) +
                              fy * ((1 - fx) * at(x, y + 1) + fx * at(x + 1, y + 1));
          EXPECT_NEAR(got, want, 1e-3) << i << " channel " << c;
        }
      }
    }
  }
}

}  // namespace
}  // namespace dimkit::matching
