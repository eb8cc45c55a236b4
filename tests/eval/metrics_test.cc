#include "eval/metrics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit::eval {
namespace {

constexpr float N = kInvalidDepth;

RasterF Make(int w, int h, std::vector<float> v) {
  RasterF r(w, h);
  std::copy(v.begin(), v.end(), r.Data());
  return r;
}

Metrics EvalOne(const RasterF& p, const RasterF& g, const RasterF* m, EvalOptions o) {
  MemoryRasterSource ps(&p, "pred"), gs(&g, "gt");
  std::unique_ptr<MemoryRasterSource> ms;
  std::vector<NamedMask> masks;
  if (m) {
    ms = std::make_unique<MemoryRasterSource>(m, "mask");
    masks.push_back({"m", ms.get()});
  }
  return Evaluate(ps, gs, masks, o).Headline();
}

TEST(Metrics, HandComputedValues) {
  // gt: 6 pixels, one invalid. pred errors e = P - G on the valid five: 0.1, -0.2, 0.4, 2.0, miss.
  const RasterF g = Make(3, 2, {10, 10, 10, 10, N, 10});
  const RasterF p = Make(3, 2, {10.1f, 9.8f, 10.4f, 12.0f, 5, N});
  EvalOptions o;
  o.gsd = 0.2;
  o.threshold = 1.5;
  o.multipliers = {1, 2.5};
  const Metrics m = EvalOne(p, g, nullptr, o);
  EXPECT_EQ(m.n_evaluated, 5);   // the invalid GT pixel is not evaluated
  EXPECT_EQ(m.n_inliers, 3);     // |2.0| >= 1.5 and the missing prediction are not inliers
  const double e[3] = {10.1f - 10.0, 9.8f - 10.0, 10.4f - 10.0};
  const double mean = (e[0] + e[1] + e[2]) / 3, mae = (std::abs(e[0]) + std::abs(e[1]) + std::abs(e[2])) / 3;
  EXPECT_NEAR(*m.bias, mean, 1e-12);
  EXPECT_NEAR(*m.mae, mae, 1e-12);
  double var = 0, var_abs = 0;
  for (double x : e) { var += (x - mean) * (x - mean); var_abs += (std::abs(x) - mae) * (std::abs(x) - mae); }
  EXPECT_NEAR(*m.sigma, std::sqrt(var / 3), 1e-12);        // population: / N_I
  EXPECT_NEAR(*m.sigma_abs, std::sqrt(var_abs / 3), 1e-12);
  EXPECT_NEAR(*m.median, e[0], 1e-7);                       // 0.1 is the middle of -0.2, 0.1, 0.4
  // |e - median| = 0, |e1 - e0|, |e2 - e0| (about 0, 0.3, 0.3): median = the smaller of the two.
  EXPECT_NEAR(*m.nmad, 1.4826 * std::min(std::abs(e[1] - e[0]), std::abs(e[2] - e[0])), 1e-6);
  EXPECT_NEAR(*m.rmse, std::sqrt((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / 3), 1e-12);
  // D_1: |e| <= 0.2 -> 0.1 and -0.2 (2 of 5); D_2.5: |e| <= 0.5 -> 3 of 5. Denominator N_E.
  EXPECT_NEAR(m.d[0], 40.0, 1e-9);
  EXPECT_NEAR(m.d[1], 60.0, 1e-9);
  EXPECT_NEAR(m.completeness, 60.0, 1e-9);
  EXPECT_NEAR(m.coverage, 80.0, 1e-9);  // 4 of 5 evaluated pixels have a prediction
  // Histogram: bins of gsd/4 = 0.05 from 0 to 1.5 -> 30 bins; 0.1 -> bin 2, 0.2 -> bin 4 (or 3
  // by rounding of 9.8f), 0.4 -> bin 8 (or 7).
  EXPECT_EQ(m.histogram.size(), 30u);
  int64_t total = 0;
  for (int64_t c : m.histogram) total += c;
  EXPECT_EQ(total, 3);
  EXPECT_NEAR(m.cumulative.back(), 60.0, 1e-9);  // running sum / N_E
}

TEST(Metrics, EvenCountMedianIsTheMeanOfTheMiddleTwo) {
  const RasterF g = Make(4, 1, {0, 0, 0, 0});
  const RasterF p = Make(4, 1, {0.1f, 0.3f, -0.5f, 0.9f});
  EvalOptions o;
  o.gsd = 0.1;
  const Metrics m = EvalOne(p, g, nullptr, o);
  EXPECT_NEAR(*m.median, (0.1f + 0.3f) / 2.0, 1e-7);
  // |e - 0.2| = 0.1, 0.1, 0.7, 0.7 -> median 0.4.
  EXPECT_NEAR(*m.nmad, 1.4826 * 0.4, 1e-6);
}

TEST(Metrics, MaskSelectsPixelsAndEmptyInlierSetGivesNulls) {
  const RasterF g = Make(3, 1, {1, 1, 1});
  const RasterF p = Make(3, 1, {1.05f, 5, 9});
  const RasterF mask = Make(3, 1, {0, 255, 255});
  EvalOptions o;
  o.gsd = 0.1;
  const Metrics m = EvalOne(p, g, &mask, o);
  EXPECT_EQ(m.n_evaluated, 2);
  EXPECT_EQ(m.n_inliers, 0);
  EXPECT_FALSE(m.mae.has_value());
  EXPECT_FALSE(m.nmad.has_value());
  EXPECT_EQ(m.completeness, 0);
  const auto j = m.ToJson(o);
  EXPECT_TRUE(j["mae"].is_null());
  EXPECT_TRUE(j["median"].is_null());
  EXPECT_EQ(j["n_evaluated"], 2);
  o.mask_min = 256;  // no mask pixel reaches it -> nothing evaluated -> clear failure
  EXPECT_INPUT_ERROR(EvalOne(p, g, &mask, o), "no evaluated pixel");
}

TEST(Metrics, AllMissingPredictions) {
  const RasterF g = Make(2, 2, {1, 2, 3, 4});
  const RasterF p = Make(2, 2, {N, N, N, N});
  EvalOptions o;
  o.gsd = 0.5;
  const Metrics m = EvalOne(p, g, nullptr, o);
  EXPECT_EQ(m.n_evaluated, 4);
  EXPECT_EQ(m.coverage, 0);
  EXPECT_EQ(m.d[0], 0);
  EXPECT_FALSE(m.sigma.has_value());
}

TEST(Metrics, ScalesAndZeroInvalid) {
  const RasterF g = Make(3, 1, {160, 0, 32});
  const RasterF p = Make(3, 1, {176, 48, 0});
  EvalOptions o;
  o.gsd = 1;
  o.threshold = 100;
  o.gt_scale = o.pred_scale = 16;
  o.zero_invalid = true;
  const Metrics m = EvalOne(p, g, nullptr, o);
  EXPECT_EQ(m.n_evaluated, 2);  // GT 0 is no data
  EXPECT_EQ(m.n_inliers, 1);    // predicted 0 is no data
  EXPECT_DOUBLE_EQ(*m.bias, 1.0);  // (176 - 160) / 16
}

TEST(Metrics, MultiplierKeysAreShortestDecimals) {
  EXPECT_EQ(MultiplierKey(1), "1");
  EXPECT_EQ(MultiplierKey(1.5), "1.5");
  EXPECT_EQ(MultiplierKey(0.25), "0.25");
  EXPECT_EQ(MultiplierKey(10), "10");
}

TEST(Metrics, BadOptionsNameTheFlag) {
  EvalOptions o;
  EXPECT_INPUT_ERROR(o.Check(), "--gsd");
  o.gsd = 1;
  o.threshold = -1;
  EXPECT_INPUT_ERROR(o.Check(), "--threshold");
  o.threshold = 1;
  o.multipliers = {1, -2};
  EXPECT_INPUT_ERROR(o.Check(), "--multipliers");
  const RasterF a(3, 3), b(3, 4);
  o.multipliers = {1};
  EXPECT_INPUT_ERROR(EvalOne(a, b, nullptr, o), "sizes must match", "3x3", "3x4");
}

// The streaming kernel against the reference written from the definitions, on random data of
// awkward sizes and block heights, with NaNs, masks and outliers.
TEST(Metrics, StreamingEqualsNaiveReference) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0, 0.3f);
  std::uniform_real_distribution<float> u01(0, 1);
  for (auto [w, h, block] : std::vector<std::tuple<int, int, int>>{{1, 1, 1}, {7, 13, 3}, {101, 37, 256}, {64, 65, 8}}) {
    RasterF g(w, h), p(w, h), m(w, h);
    for (size_t i = 0; i < g.Size(); ++i) {
      g.Data()[i] = u01(rng) < 0.1f ? N : 100 + 10 * u01(rng);
      p.Data()[i] = u01(rng) < 0.1f ? N : g.Data()[i] + (u01(rng) < 0.1f ? 5 * noise(rng) : noise(rng));
      m.Data()[i] = u01(rng) < 0.3f ? 0 : 200;
    }
    EvalOptions o;
    o.gsd = 0.08;
    o.threshold = 1.0;
    o.block_rows = block;
    const Metrics fast = EvalOne(p, g, &m, o);
    const Metrics ref = EvaluateNaive(p.Vector(), g.Vector(), &m.Vector(), o);
    SCOPED_TRACE(StrCat(w, "x", h));
    ASSERT_EQ(fast.n_evaluated, ref.n_evaluated);
    ASSERT_EQ(fast.n_inliers, ref.n_inliers);
    if (ref.n_inliers == 0) continue;
    EXPECT_NEAR(*fast.mae, *ref.mae, 1e-12);
    EXPECT_NEAR(*fast.sigma, *ref.sigma, 1e-12);
    EXPECT_NEAR(*fast.sigma_abs, *ref.sigma_abs, 1e-12);
    // Medians are taken over float32 copies of e: within half a float ulp of the reference.
    EXPECT_NEAR(*fast.median, *ref.median, 1e-7);
    EXPECT_NEAR(*fast.nmad, *ref.nmad, 1e-7);
    EXPECT_NEAR(*fast.rmse, *ref.rmse, 1e-12);
    for (size_t k = 0; k < ref.d.size(); ++k) EXPECT_NEAR(fast.d[k], ref.d[k], 1e-12);
    EXPECT_NEAR(fast.completeness, ref.completeness, 1e-12);
  }
}

}  // namespace
}  // namespace dimkit::eval
