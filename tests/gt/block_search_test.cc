#include "gt/block_search.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "gt/knn_grid.h"

namespace dimkit::gt {
namespace {

// Points in grid-cell order with a few removed, as FilterVisibility holds them in a later pass.
struct Scene {
  std::vector<float> u, v, range;
  std::vector<uint8_t> gone;
};

// Uneven density (a dense patch, a sparse band), positions snapped to a quarter pixel for half
// of the points so that equal distances (ties at the k-th) occur, a near layer over parts.
Scene MakeScene(uint32_t seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<float> u, v, r;
  for (int i = 0; i < 6000; ++i) {
    float x = 120 * unit(g), y = 120 * unit(g);
    if (y > 100 && unit(g) < 0.85f) continue;                  // sparse band
    if (unit(g) < 0.3f) { x = 40 + 20 * unit(g); y = 40 + 20 * unit(g); }  // dense patch
    if (unit(g) < 0.5f) { x = std::round(x * 4) / 4; y = std::round(y * 4) / 4; }
    u.push_back(x);
    v.push_back(y);
    // A near layer over half the points of a disc and of a thin stripe.
    const bool raised = (std::hypot(x - 80, y - 80) < 20 || (x > 10 && x < 13)) && unit(g) < 0.5f;
    r.push_back(raised ? 95 + 2 * unit(g) : 100 + 4 * unit(g));  // layers overlap the gap
  }
  const ImageKnn sorter(u, v, {}, 0, /*coordinates=*/false);
  Scene s;
  for (uint32_t i : sorter.CellOrder()) {
    s.u.push_back(u[i]);
    s.v.push_back(v[i]);
    s.range.push_back(r[i]);
    s.gone.push_back(unit(g) < 0.1f);
  }
  return s;
}

// The k nearest surviving points to i by brute force, as (squared distance, index), ties by
// index.
std::vector<std::pair<float, uint32_t>> Brute(const Scene& s, uint32_t i, int k) {
  std::vector<std::pair<float, uint32_t>> all;
  for (uint32_t j = 0; j < s.u.size(); ++j) {
    if (j == i || s.gone[j]) continue;
    const float du = s.u[j] - s.u[i], dv = s.v[j] - s.v[i];
    all.emplace_back(du * du + dv * dv, j);
  }
  std::sort(all.begin(), all.end());
  all.resize(std::min<size_t>(k, all.size()));
  return all;
}

// Every query of every cell against brute force: Select's k-th and neighbour set, AnyFront's
// verdict, and NoFrontWithin both as specified (exactly: at least k others nearer than sqrt(t)
// and none of them in front) and as used (then no front point among the k nearest, and the
// k-th nearer than sqrt(t)).
TEST(BlockSearch, EqualsBruteForce) {
  constexpr int kK = 27;
  constexpr float kGap = 3;
  for (uint32_t seed : {1u, 2u}) {
    const Scene s = MakeScene(seed);
    const ImageKnn sorter(s.u, s.v, {}, 0, false);
    const ImageKnn grid = sorter.Permuted(s.u, s.v);
    BlockSearch block;
    int queries = 0, selected = 0, passed = 0, front_found = 0;
    std::vector<uint32_t> out;
    std::vector<float> d2;
    for (int cy = 0; cy < grid.Ny(); ++cy)
      for (int cx = 0; cx < grid.Nx(); ++cx) {
        const size_t c = static_cast<size_t>(cy) * grid.Nx() + cx;
        if (grid.Start(c) == grid.Start(c + 1)) continue;
        block.Gather(grid, s.u, s.v, s.range, s.gone, cx, cy);
        const float guess = block.Guess(grid, kK);
        for (uint32_t i = grid.Start(c); i < grid.Start(c + 1); ++i) {
          if (s.gone[i]) continue;
          ++queries;
          const auto brute = Brute(s, i, kK);
          ASSERT_EQ(brute.size(), static_cast<size_t>(kK));
          const float limit = s.range[i] - kGap;
          const float reach2 = BlockSearch::Reach2(grid, s.u[i], s.v[i], cx, cy);
          bool brute_front = false;
          for (const auto& [dist2, j] : brute) brute_front |= s.range[j] < limit;
          front_found += brute_front;

          for (float t : {std::min(guess, reach2), 0.5f * reach2, reach2}) {
            int within = 0;
            bool front_within = false;
            for (uint32_t j = 0; j < s.u.size(); ++j) {
              if (j == i || s.gone[j]) continue;
              const float du = s.u[j] - s.u[i], dv = s.v[j] - s.v[i];
              if (du * du + dv * dv < t) { ++within; front_within |= s.range[j] < limit; }
            }
            const bool ok = block.NoFrontWithin(s.u[i], s.v[i], limit, t, kK);
            ASSERT_EQ(ok, within >= kK && !front_within) << "seed " << seed << " point " << i << " t " << t;
            if (ok) {
              ++passed;
              EXPECT_FALSE(brute_front);
              EXPECT_LT(brute.back().first, t);
            }
          }

          if (!block.Select(s.u, s.v, i, reach2, kK)) {
            // Not provable inside the block: the k-th lies at or beyond the block's reach.
            EXPECT_GE(brute.back().first, reach2 * (1 - 1e-4f));
            continue;
          }
          ++selected;
          ASSERT_EQ(block.Kth(), brute.back().first) << "point " << i;
          // 1: a front point is among the k nearest; 0: none is; 2: a front point is tied at
          // the k-th distance (Output then decides).
          const int any = block.AnyFront(limit);
          if (brute_front) EXPECT_NE(any, 0) << "point " << i;
          else EXPECT_NE(any, 1) << "point " << i;
          block.Output(&out, &d2);
          ASSERT_EQ(out.size(), brute.size());
          std::vector<uint32_t> want;
          for (const auto& [dist2, j] : brute) want.push_back(j);
          std::sort(out.begin(), out.end());
          std::sort(want.begin(), want.end());
          EXPECT_EQ(out, want) << "point " << i;
        }
      }
    // The paths were taken: most queries provable in the block, the counting test deciding many
    // (at all three radii together), points with a front neighbour among their k nearest.
    EXPECT_GT(selected, queries * 8 / 10);
    EXPECT_GT(passed, queries / 2);
    EXPECT_GT(front_found, queries / 20);
  }
}

}  // namespace
}  // namespace dimkit::gt
