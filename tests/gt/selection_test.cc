#include "gt/selection.h"

#include <random>

#include <gtest/gtest.h>

namespace dimkit::gt {
namespace {

TEST(Selection, NearestPerPixelAndFrontSurface) {
  ProjectedPoints p;
  p.Push(5.1f, 5.0f, 30, 30, 2);   // pixel (5, 5): two points, the nearer wins
  p.Push(4.9f, 5.1f, 20, 20, 2);
  p.Push(6.0f, 5.0f, 20.05f, 20.05f, 2);  // same surface next door
  p.Push(8.0f, 8.0f, 35, 35, 2);   // behind a nearer neighbour in its window
  p.Push(9.0f, 8.0f, 20, 20, 2);
  const std::vector<uint8_t> keep(p.Size(), 1);
  const SparseDepth s = SelectClosest(p, keep, 12, 12, 1e-3, SelectionOptions());
  EXPECT_EQ(s.value.At(5, 5), 20);
  EXPECT_EQ(s.value.At(6, 5), 20.05f);
  EXPECT_FALSE(IsValid(s.value.At(8, 8)));
  EXPECT_EQ(s.behind_front, 1u);
  EXPECT_EQ(s.selected, 3u);
  EXPECT_EQ(s.candidates, 5u);
}

// Layered random points (a ground, raised blocks, stray points behind), some dropped by the
// keep mask, some outside the image or in its margin, equal ranges for the tie rule: the
// parallel selection gives the reference's pixels, values and counts exactly.
TEST(Selection, EqualsReference) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(-6, 306), V(-6, 206), coin(0, 1);
  for (int margin : {0, 3}) {
    ProjectedPoints p;
    for (int k = 0; k < 120000; ++k) {
      const float u = U(rng), v = V(rng);
      const bool block = (static_cast<int>(u) / 40 + static_cast<int>(v) / 40) % 3 == 0;
      float range = block ? 480.0f : 500.0f + 0.01f * u;
      if (coin(rng) < 0.1f) range += 5;                    // hidden behind its neighbours
      if (coin(rng) < 0.05f) range = std::round(range);    // ties
      p.Push(u, v, range, range * 0.99f, 2);
    }
    std::vector<uint8_t> keep(p.Size(), 1);
    for (auto& k : keep) k = coin(rng) < 0.9f;
    SelectionOptions o;
    const SparseDepth a = SelectClosest(p, keep, 300, 200, 1e-3, o, margin);
    const SparseDepth b = SelectClosestReference(p, keep, 300, 200, 1e-3, o, margin);
    ASSERT_EQ(a.index.Vector(), b.index.Vector()) << "margin " << margin;
    for (size_t i = 0; i < a.value.Size(); ++i) {
      const float x = a.value.Data()[i], y = b.value.Data()[i];
      ASSERT_TRUE(x == y || (!IsValid(x) && !IsValid(y))) << "pixel " << i;
    }
    EXPECT_EQ(a.candidates, b.candidates);
    EXPECT_EQ(a.selected, b.selected);
    EXPECT_EQ(a.behind_front, b.behind_front);
    EXPECT_GT(a.behind_front, 1000u);  // the front test had work to do
  }
}

}  // namespace
}  // namespace dimkit::gt
