// The consistency check keeps what the queries' depth maps confirm and removes the rest.
#include <gtest/gtest.h>

#include "matching/consistency.h"
#include "sim/plane_scene.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

TEST(Consistency, RemovesWhatNoQueryConfirms) {
  // Three nadir views 100 m above a plane: every true depth is 100 m.
  const PinholeCamera ref = sim::NadirPinhole(120, 90, 300, 0, 100, -0.05);
  const PinholeCamera q1 = sim::NadirPinhole(120, 90, 300, 10, 100, -0.05);
  const PinholeCamera q2 = sim::NadirPinhole(120, 90, 300, -10, 100, -0.05);
  DepthMap d(120, 90, 100.f), d1(120, 90, 100.f), d2(120, 90, 100.f);
  for (int y = 30; y < 50; ++y)
    for (int x = 40; x < 70; ++x) d.At(x, y) = 97.f;  // 3 % off: a blunder
  // The reference spans X in [-20, 20] m, q1 [-10, 30], q2 [-30, 10]; q2 has no depth for
  // X >= 3.3 m (its columns >= 100).
  for (int y = 0; y < 90; ++y)
    for (int x = 100; x < 120; ++x) d2.At(x, y) = kInvalidDepth;
  ConsistencyOptions o;
  DepthMap a = d;
  ConsistencyStats s = FilterByConsistency(&a, ref, {{&d1, &q1}, {&d2, &q2}}, o);
  EXPECT_EQ(s.checked, 120 * 90);
  EXPECT_EQ(s.removed, 20 * 30) << "only the blunder";
  EXPECT_FALSE(IsValid(a.At(50, 40)));
  EXPECT_TRUE(IsValid(a.At(20, 20)));
  // Two confirmations: only X in [-10, 3.3) m (reference columns ~30-70) outside the blunder.
  o.min_agreeing = 2;
  a = d;
  s = FilterByConsistency(&a, ref, {{&d1, &q1}, {&d2, &q2}}, o);
  EXPECT_TRUE(IsValid(a.At(45, 10)));
  EXPECT_FALSE(IsValid(a.At(50, 40)));
  EXPECT_FALSE(IsValid(a.At(5, 45)));
  EXPECT_FALSE(IsValid(a.At(100, 45)));
  EXPECT_NEAR(double(s.kept), 40.0 * 90 - 20 * 30, 2 * 90);
  o.min_agreeing = 0;
  EXPECT_INPUT_ERROR(FilterByConsistency(&a, ref, {}, o), "--consistency-min");
}

}  // namespace
}  // namespace dimkit::matching
