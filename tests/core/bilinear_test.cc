#include "core/bilinear.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace dimkit {
namespace {

// The definitions, corner by corner, written apart from the sampler.
double NaiveSpreads(const RasterF& r, double x, double y) {
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= r.Width() || y0 + 1 >= r.Height()) return NAN;
  const double fx = x - x0, fy = y - y0;
  double s = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) s += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * r.At(x0 + dx, y0 + dy);
  return s;  // NaN when any corner is
}
double NaiveValidCorners(const RasterF& r, double x, double y) {
  if (x < -0.5 || y < -0.5 || x > r.Width() - 0.5 || y > r.Height() - 0.5) return NAN;
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  double s = 0, w = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      if (!r.Contains(x0 + dx, y0 + dy) || !IsValid(r.At(x0 + dx, y0 + dy))) continue;
      const double wt = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      s += wt * r.At(x0 + dx, y0 + dy), w += wt;
    }
  return w > 1e-9 ? s / w : NAN;
}

TEST(SampleBilinear, BothRulesMatchTheirDefinitionsOnRastersWithHoles) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> v(-50, 50);
  std::uniform_real_distribution<double> pos(-1.5, 9.5);
  RasterF r(9, 7);
  for (float& x : r.Vector()) x = v(rng);
  for (int k = 0; k < 8; ++k) r.At(int(rng() % 9), int(rng() % 7)) = kInvalidDepth;
  int checked_nan = 0, checked_value = 0;
  for (int i = 0; i < 5000; ++i) {
    const double x = pos(rng), y = pos(rng) * 0.75;
    const double a = SampleBilinear(r, x, y, BilinearNodata::kNanSpreads), na = NaiveSpreads(r, x, y);
    const double b = SampleBilinear(r, x, y, BilinearNodata::kValidCorners), nb = NaiveValidCorners(r, x, y);
    ASSERT_EQ(std::isnan(a), std::isnan(na)) << x << ", " << y;
    ASSERT_EQ(std::isnan(b), std::isnan(nb)) << x << ", " << y;
    if (!std::isnan(a)) {
      EXPECT_NEAR(a, na, 1e-9);
      ++checked_value;
    }
    if (std::isnan(a) && !std::isnan(b)) ++checked_nan;  // where the two rules differ
    if (!std::isnan(b)) EXPECT_NEAR(b, nb, 1e-9);
  }
  EXPECT_GT(checked_value, 1000);
  EXPECT_GT(checked_nan, 100);
}

TEST(SampleBilinear, AHoleSpreadsInOneRuleAndIsSkippedInTheOther) {
  RasterF r(3, 3, 10.0f);
  r.At(1, 1) = kInvalidDepth;
  EXPECT_TRUE(std::isnan(SampleBilinear(r, 0.5, 0.5, BilinearNodata::kNanSpreads)));
  EXPECT_DOUBLE_EQ(SampleBilinear(r, 0.5, 0.5, BilinearNodata::kValidCorners), 10.0);
  // A plane is reproduced exactly between centres by both.
  RasterF p(4, 4);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) p.At(i, j) = float(2 * i - 3 * j);
  EXPECT_NEAR(SampleBilinear(p, 1.25, 2.5, BilinearNodata::kNanSpreads), 2 * 1.25 - 3 * 2.5, 1e-12);
  EXPECT_NEAR(SampleBilinear(p, 1.25, 2.5, BilinearNodata::kValidCorners), 2 * 1.25 - 3 * 2.5, 1e-12);
  // Beyond the outer centres: nothing in one rule, the edge in the other (up to half a pixel).
  EXPECT_TRUE(std::isnan(SampleBilinear(p, 3.2, 1, BilinearNodata::kNanSpreads)));
  EXPECT_NEAR(SampleBilinear(p, 3.2, 1, BilinearNodata::kValidCorners), 2 * 3 - 3, 1e-12);
  EXPECT_TRUE(std::isnan(SampleBilinear(p, 3.6, 1, BilinearNodata::kValidCorners)));
}

}  // namespace
}  // namespace dimkit
