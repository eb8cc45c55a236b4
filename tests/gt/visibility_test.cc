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

// Just inside a roof's border the roof's points lie on one side only, yet one of them is a
// pixel away: the ground point there is hidden (c). Two pixels away it is not.
TEST(IsHidden, NearFrontPointHidesWithoutSurrounding) {
  auto hood = [](float nearest) {
    Hood h;
    h.Add(90.0f, nearest, 0.0f);
    for (int k = 0; k < 13; ++k) {
      const float a = -1.04f + 0.16f * k;  // the roof: within +/- 60 degrees of +x
      h.Add(90.0f, 3 * std::cos(a), 3 * std::sin(a));
    }
    for (int k = 0; k < 13; ++k) h.Add(110.0f + 0.01f * k, -2.0f - 0.1f * k, 0.5f * (k - 6));
    return h;
  };
  VisibilityOptions o;
  const Hood close = hood(1.0f), far = hood(2.0f);
  EXPECT_TRUE(IsHidden(110.0f, close.range, close.du, close.dv, o));
  EXPECT_FALSE(IsHidden(110.0f, far.range, far.du, far.dv, o));
  VisibilityOptions off = o;
  off.near_front_px = 0;
  EXPECT_FALSE(IsHidden(110.0f, close.range, close.du, close.dv, off));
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

// The one-pass surround test against sorting every direction, on random direction sets: all
// around, within arcs on both sides of the gap limit, clustered, with repeats and opposites.
TEST(Surrounds, EqualsReference) {
  std::mt19937 g(3);
  std::uniform_real_distribution<float> unit(0, 1);
  int surrounded = 0, open = 0;
  for (double limit : {90.0, 150.0, 180.0, 200.0, 220.0, 270.0, 330.0}) {
    for (int trial = 0; trial < 4000; ++trial) {
      const int n = 3 + trial % 25;
      const float start = 2 * static_cast<float>(M_PI) * unit(g);
      // Arc width: anything up to 360 degrees, often close to the one that leaves a gap equal
      // to the limit.
      const float width = trial % 2 ? 2 * static_cast<float>(M_PI) * unit(g)
                                    : static_cast<float>((360 - limit) * M_PI / 180) * (0.9f + 0.2f * unit(g));
      std::vector<float> x, y;
      for (int i = 0; i < n; ++i) {
        float a = start + width * unit(g);
        if (trial % 7 == 0 && i > 0 && unit(g) < 0.3f) a = std::atan2(y[0], x[0]);       // repeated
        if (trial % 11 == 0 && i > 0 && unit(g) < 0.3f) a = std::atan2(-y[0], -x[0]);  // opposite
        const float r = 0.5f + 4 * unit(g);
        x.push_back(r * std::cos(a));
        y.push_back(r * std::sin(a));
      }
      const bool want = SurroundsReference(x, y, limit);
      ASSERT_EQ(Surrounds(x, y, limit), want) << "limit " << limit << " trial " << trial;
      (want ? surrounded : open)++;
    }
  }
  // Both answers are common.
  EXPECT_GT(surrounded, 5000);
  EXPECT_GT(open, 5000);
  // Fewer than three directions, or one repeated, never surround.
  EXPECT_FALSE(Surrounds({1, -1}, {0, 0}, 220));
  EXPECT_FALSE(Surrounds({1, 2, 3}, {1, 2, 3}, 220));
  EXPECT_TRUE(Surrounds({1, -0.5f, -0.5f}, {0, 0.8f, -0.8f}, 220));
}

void ExpectEqualsReference(const ProjectedPoints& p) {
  for (int iterations : {1, 10}) {
    VisibilityOptions o;
    o.max_iterations = iterations;
    const VisibilityResult fast = FilterVisibility(p, o), ref = FilterVisibilityReference(p, o);
    ASSERT_EQ(fast.passes.size(), ref.passes.size()) << iterations;
    for (size_t k = 0; k < ref.passes.size(); ++k) EXPECT_EQ(fast.passes[k].removed, ref.passes[k].removed) << k;
    EXPECT_EQ(fast.keep, ref.keep);
    EXPECT_GT(ref.removed, 100u);  // the scene has occlusions
    EXPECT_LT(fast.passes[0].searched, fast.passes[0].evaluated);  // the pre-test did work
  }
}

// The optimised filter (batched block K-NN, pre-test, re-evaluation of changed neighbourhoods
// only) against the reference that evaluates every survivor by brute force in every pass: a
// small city-like scene with several depth layers, uneven density and sparse corners, so every
// path (pre-test, block search, ring-search fallback, long-reach re-evaluation) is taken.
TEST(FilterVisibility, EqualsReference) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(0, 1), noise(-0.02f, 0.02f);
  ProjectedPoints p;
  auto box_height = [](float u, float v) -> float {
    if (u > 30 && u < 70 && v > 20 && v < 60) return 25;   // tall block
    if (u > 90 && u < 110 && v > 70 && v < 120) return 8;  // low block
    if (std::hypot(u - 60, v - 100) < 12) return 15;       // round tower
    return 0;
  };
  for (int i = 0; i < 5000; ++i) {
    // Denser on the left, a sparse band at the bottom.
    float u = 140 * std::pow(unit(rng), 1.3f), v = 140 * unit(rng);
    if (v > 125 && unit(rng) < 0.8f) continue;
    const float h = box_height(u, v);
    // A perspective-like shift away from the image centre for raised points (their facade and
    // top hide the ground behind them), range falling with height.
    const float s = 1 + h / 120;
    p.Push(70 + (u - 70) * s, 70 + (v - 70) * s, 200 - h, 200 - h + noise(rng), 2);
  }
  ExpectEqualsReference(p);
  // Layered patches at very uneven density: many passes remove points, reaches are long in the
  // sparse parts (the re-evaluation's far path).
  for (int seed = 0; seed < 3; ++seed) {
    std::mt19937 g(seed);
    ProjectedPoints q;
    struct Disc { float u, v, r, range, density; };
    std::vector<Disc> discs;
    for (int d = 0; d < 12; ++d)
      discs.push_back({200 * unit(g), 200 * unit(g), 10 + 40 * unit(g), 100 + 30 * unit(g), 0.05f + 2 * unit(g)});
    for (int i = 0; i < 6000; ++i) {
      const float u = 200 * unit(g), v = 200 * unit(g);
      float range = 140, density = 0.2f;
      for (const Disc& d : discs)
        if (std::hypot(u - d.u, v - d.v) < d.r && unit(g) < 0.7f) { range = std::min(range, d.range); density = d.density; }
      if (unit(g) > density) continue;
      q.Push(u, v, range, range + noise(g), 2);
    }
    ExpectEqualsReference(q);
  }
}

// Rings of near points around patches of far ones, at the benchmark's density, inner radii on
// both sides of the K-NN radius (about 4.5 px): whether ring points are among a patch point's k
// nearest is decided at the k-th distance, where the block search's counting test must be exact,
// and the passes erode each patch inwards, so points passed as visible early become hidden once
// their neighbours go (the re-evaluation must find them from the reach it stored).
TEST(FilterVisibility, NearLayersEqualReference) {
  std::mt19937 g(11);
  std::uniform_real_distribution<float> unit(0, 1), noise(-0.02f, 0.02f);
  ProjectedPoints p;
  const float size = 150;
  for (int i = 0; i < static_cast<int>(0.45f * size * size); ++i)
    p.Push(size * unit(g), size * unit(g), 150, 150 + noise(g), 2);
  for (int ring = 0; ring < 9; ++ring) {
    const float cu = 25 + 50 * (ring % 3), cv = 25 + 50 * (ring / 3), inner = 3 + 1.5f * ring;
    const float outer = inner + 3;
    const int n = static_cast<int>(0.6f * M_PI * (outer * outer - inner * inner));
    for (int i = 0; i < n; ++i) {
      const float a = 2 * static_cast<float>(M_PI) * unit(g);
      const float r = std::sqrt(inner * inner + (outer * outer - inner * inner) * unit(g));
      p.Push(cu + r * std::cos(a), cv + r * std::sin(a), 120, 120 + noise(g), 6);
    }
  }
  ExpectEqualsReference(p);
  // A sparse near layer over a dense far patch: in the first pass most far points have no near
  // point among their k nearest and are passed by the counting test; each removal widens its
  // neighbours' k nearest towards more near points, so the later passes hide many of them,
  // which only works if the re-evaluation finds them from the reach bound it stored.
  ProjectedPoints q;
  for (int i = 0; i < 5000; ++i) q.Push(60 * unit(g), 60 * unit(g), 150, 150 + noise(g), 2);
  for (int i = 0; i < 400; ++i) q.Push(60 * unit(g), 60 * unit(g), 120, 120 + noise(g), 6);
  ExpectEqualsReference(q);
}

}  // namespace
}  // namespace dimkit::gt
