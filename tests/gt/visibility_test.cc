#include "gt/visibility.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace dimkit::gt {
namespace {

struct Hood {
  std::vector<float> range, du, dv;
  void Add(float r, float u, float v) { range.push_back(r); du.push_back(u); dv.push_back(v); }
};

// A floor point seen through a wall in front of it: wall points all around it in the image.
TEST(IsHidden, WallInFrontOfFloor) {
  Hood h;
  for (int k = 0; k < 20; ++k) h.Add(100.0f + 0.01f * k, 3 * std::cos(k * 0.314f), 3 * std::sin(k * 0.314f));
  for (int k = 0; k < 7; ++k) h.Add(110.0f + 0.02f * k, 1.5f * std::cos(k), 1.5f * std::sin(k));
  VisibilityOptions o;
  EXPECT_TRUE(IsHidden(110.05f, h.range, h.du, h.dv, o));
  // The wall point itself is visible.
  EXPECT_FALSE(IsHidden(100.1f, h.range, h.du, h.dv, o));
}

// A tilted roof, no occlusion: ranges vary smoothly. Biasutti's score alone rejects the far
// half; the guards keep it.
TEST(IsHidden, FlatNeighbourhoodIsNotEroded) {
  Hood h;
  for (int y = -2; y <= 2; ++y)
    for (int x = -3; x <= 2; ++x)
      if (x || y) h.Add(100.0f + 0.1f * x + 0.05f * y, x * 2.0f, y * 2.0f);
  VisibilityOptions o;
  const float far = 100.25f;  // on the far side of the neighbourhood
  EXPECT_FALSE(IsHidden(far, h.range, h.du, h.dv, o));
  VisibilityOptions alone = o;
  alone.guards = false;
  EXPECT_TRUE(IsHidden(far, h.range, h.du, h.dv, alone));  // the erosion the guards prevent
}

// Two surfaces at a discontinuity: a visible ground point beside a roof edge has the roof on
// one side only; a hidden point inside the roof's image region is surrounded.
TEST(IsHidden, TwoSurfacesAtADiscontinuity) {
  Hood beside, inside;
  // Half a neighbourhood radius from the roof edge, the roof fills 2 acos(0.5) = 120 degrees of
  // directions: an angular gap of 240 degrees, beyond the 220 that count as surrounded.
  for (int k = 0; k < 14; ++k) {
    const float a = -1.04f + 0.16f * k;  // within +/- 60 degrees of +x
    beside.Add(90.0f, 3 * std::cos(a), 3 * std::sin(a));
  }
  for (int k = 0; k < 13; ++k) beside.Add(110.0f + 0.01f * k, -2.0f - 0.1f * k, 0.5f * (k - 6));
  VisibilityOptions o;
  EXPECT_FALSE(IsHidden(110.0f, beside.range, beside.du, beside.dv, o));
  // Right at the outline (roof over 160 degrees) the default counts the point as hidden: the
  // boundary band is ambiguous by sampling, and docs/gt.md explains the 220 degree trade-off.
  VisibilityOptions strict = o;
  strict.surround_deg = 180;
  Hood edge;
  for (int k = 0; k < 14; ++k) {
    const float a = -1.4f + 0.215f * k;
    edge.Add(90.0f, 3 * std::cos(a), 3 * std::sin(a));
  }
  for (int k = 0; k < 13; ++k) edge.Add(110.0f + 0.01f * k, -2.0f - 0.1f * k, 0.5f * (k - 6));
  EXPECT_TRUE(IsHidden(110.0f, edge.range, edge.du, edge.dv, o));
  EXPECT_FALSE(IsHidden(110.0f, edge.range, edge.du, edge.dv, strict));
  for (int k = 0; k < 27; ++k) inside.Add(k < 18 ? 90.0f : 110.0f, 3 * std::cos(k * 0.7f), 3 * std::sin(k * 0.7f));
  EXPECT_TRUE(IsHidden(110.0f, inside.range, inside.du, inside.dv, o));
}

// A floor (range 120) seen around a plate (range 100) that covers the middle of the image: the
// floor points under the plate are hidden and must go, every other point must stay.
TEST(FilterVisibility, PlateOverFloor) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> pos(0, 200), noise(-0.01f, 0.01f);
  ProjectedPoints p;
  std::vector<int> truth;  // 1 hidden
  for (int i = 0; i < 6000; ++i) {
    const float u = pos(rng), v = pos(rng);
    const bool under = u > 60 && u < 140 && v > 60 && v < 140;
    p.Push(u, v, 120, 120 + 0.001f * u + noise(rng), 2);
    truth.push_back(under);
  }
  for (int i = 0; i < 2500; ++i) {
    const float u = 60 + 80 * pos(rng) / 200, v = 60 + 80 * pos(rng) / 200;
    p.Push(u, v, 100, 100 + noise(rng), 6);
    truth.push_back(0);
  }
  const VisibilityResult r = FilterVisibility(p, VisibilityOptions());
  int hidden = 0, removed = 0, visible = 0, kept = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i]) { ++hidden; removed += !r.keep[i]; }
    else { ++visible; kept += r.keep[i]; }
  }
  EXPECT_GE(100.0 * removed / hidden, 97.0);
  EXPECT_GE(100.0 * kept / visible, 99.0);
  ASSERT_FALSE(r.passes.empty());
  EXPECT_EQ(r.passes.front().evaluated, p.Size());
  if (r.passes.size() > 1) {
    EXPECT_LT(r.passes[1].evaluated, p.Size());  // only changed neighbourhoods
  }
  EXPECT_EQ(r.kept + r.removed, p.Size());
}

}  // namespace
}  // namespace dimkit::gt
