// SGM on envelope volumes against a naive implementation of the recurrence on a dense volume
// (hypotheses outside a pixel's range are infinite there), and the winner-take-all rules.
#include <algorithm>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "matching/sgm.h"

namespace dimkit::matching {
namespace {

constexpr int kInf = 1 << 28;

// L_r(p, d) = C(p, d) + min(L(p - r, d), L(p - r, d +- 1) + P1, min_k L(p - r, k) + P2)
//             - min_k L(p - r, k), over a dense W x H x D array; cells outside p's range are
// never read by p's successors as anything but "absent", i.e. only the jump reaches them.
std::vector<int> NaiveSgm(const CostVolume& c, const RasterF* guide, const SgmOptions& o) {
  const int W = c.Width(), H = c.Height(), D = c.Depth();
  const int p1 = int(std::lround(o.p1 * kCostScale)), p2 = int(std::lround(o.p2 * kCostScale));
  auto in = [&](int x, int y, int d) { return d >= c.Begin(x, y) && d < c.Begin(x, y) + c.Count(x, y); };
  std::vector<int> sum(size_t(W) * H * D, 0);
  for (const auto& dir : SgmDirections(o.paths)) {
    const int dx = dir[0], dy = dir[1];
    std::vector<int> L(size_t(W) * H * D, kInf);
    std::vector<int> mins(size_t(W) * H, kInf);
    std::vector<bool> done(size_t(W) * H, false);
    // Visit every pixel after its predecessor by recursion-free repeated sweeps.
    bool progress = true;
    while (progress) {
      progress = false;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          if (done[y * W + x]) continue;
          const int px = x - dx, py = y - dy;
          const bool has = px >= 0 && py >= 0 && px < W && py < H;
          if (has && !done[py * W + px]) continue;
          int mn = kInf;
          for (int d = 0; d < D; ++d) {
            if (!in(x, y, d)) continue;
            const int cost = c.Cell(x, y)[d - c.Begin(x, y)];
            int v = cost;
            if (has) {
              const int P2 = guide ? AdaptiveP2(p1, p2, guide->At(x, y), guide->At(px, py), float(1 / o.p2_gamma)) : p2;
              const int m = mins[py * W + px];
              auto l = [&](int dd) { return dd >= 0 && dd < D && in(px, py, dd) ? L[(size_t(py) * W + px) * D + dd] : kInf; };
              int best = m + P2;
              best = std::min(best, l(d));
              best = std::min(best, l(d - 1) + p1);
              best = std::min(best, l(d + 1) + p1);
              v = cost + best - m;
            }
            L[(size_t(y) * W + x) * D + d] = v;
            mn = std::min(mn, v);
          }
          mins[y * W + x] = mn;
          done[y * W + x] = true;
          progress = true;
        }
    }
    for (size_t i = 0; i < L.size(); ++i)
      if (L[i] < kInf) sum[i] += L[i];
  }
  return sum;
}

CostVolume RandomVolume(int W, int H, int D, std::mt19937* rng, bool full) {
  Envelope e = Envelope::Full(W, H, D);
  if (!full)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        e.begin.At(x, y) = int((*rng)() % (D / 2));
        e.count.At(x, y) = 1 + int((*rng)() % (D - e.begin.At(x, y)));
      }
  CostVolume v(e);
  for (int64_t i = 0; i < v.Cells(); ++i) v.Data()[i] = uint16_t((*rng)() % (kCostScale + 1));
  return v;
}

TEST(Sgm, AggregationEqualsNaiveRecurrence) {
  std::mt19937 rng(5);
  for (int paths : {8, 16})
    for (bool adaptive : {false, true})
      for (bool full : {true, false}) {
        const int W = 13 + paths / 8, H = 9 + int(adaptive), D = 11;
        const CostVolume c = RandomVolume(W, H, D, &rng, full);
        RasterF guide(W, H);
        for (float& g : guide.Vector()) g = float(rng() % 256);
        SgmOptions o;
        o.paths = paths;
        o.adaptive_p2 = adaptive;
        const CostVolume s = AggregateSgm(c, adaptive ? &guide : nullptr, o);
        const std::vector<int> want = NaiveSgm(c, adaptive ? &guide : nullptr, o);
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x)
            for (int k = 0; k < c.Count(x, y); ++k)
              ASSERT_EQ(int(s.Cell(x, y)[k]), want[(size_t(y) * W + x) * D + c.Begin(x, y) + k])
                  << "paths " << paths << " adaptive " << adaptive << " full " << full << " at "
                  << x << "," << y << " k " << k;
      }
}

TEST(Sgm, AdaptiveP2HalvesAtGammaAndStaysAboveP1) {
  EXPECT_EQ(AdaptiveP2(30, 256, 100, 100, 1 / 12.f), 256);
  EXPECT_EQ(AdaptiveP2(30, 256, 112, 100, 1 / 12.f), 128);
  EXPECT_EQ(AdaptiveP2(30, 256, 100, 112, 1 / 12.f), 128);
  EXPECT_EQ(AdaptiveP2(30, 256, 255, 0, 1 / 12.f), 30);
}

TEST(Sgm, WinnersSubpixelAndUniqueness) {
  Envelope e = Envelope::Full(2, 1, 7);
  CostVolume v(e);
  // Pixel 0: a symmetric valley at 3 -> exactly 3; pixel 1: steeper on the left -> above 2.
  const uint16_t a[7] = {90, 60, 30, 10, 30, 60, 90}, b[7] = {90, 80, 12, 10, 11, 60, 90};
  std::copy(a, a + 7, v.Cell(0, 0));
  std::copy(b, b + 7, v.Cell(1, 0));
  SgmOptions o;
  Winners w = SelectWinners(v, 8, o);
  EXPECT_FLOAT_EQ(w.index.At(0, 0), 3.0f);
  EXPECT_GT(w.index.At(1, 0), 3.0f);  // the right neighbour is lower: towards 4
  EXPECT_LT(w.index.At(1, 0), 3.5f);
  EXPECT_NEAR(w.confidence.At(0, 0), (60 - 10) / (8.0 * kCostScale), 1e-7);
  o.uniqueness = 0.5;  // second best 60 vs 10: unique; make pixel 1 ambiguous
  v.Cell(1, 0)[6] = 15;
  w = SelectWinners(v, 8, o);
  EXPECT_TRUE(IsValid(w.index.At(0, 0)));
  EXPECT_FALSE(IsValid(w.index.At(1, 0)));
}

TEST(Sgm, LeftRightCheckRejectsInconsistentWinners) {
  // 4 pixels, disparities 0..2: left pixels 2 and 3 both claim right pixel 1.
  Envelope e = Envelope::Full(4, 1, 3);
  CostVolume s(e, 100);
  s.Cell(0, 0)[0] = 1;  // x 0 -> d 0 -> right 0
  s.Cell(1, 0)[0] = 1;  // x 1 -> right 1 (cost 1)
  s.Cell(2, 0)[1] = 5;  // x 2 -> d 1 -> right 1 (cost 5): loses right 1 to x 1
  s.Cell(3, 0)[1] = 1;  // x 3 -> d 1 -> right 2
  Winners w = SelectWinners(s, 8, SgmOptions{});
  const Raster<int32_t> right = RightWinners(s, 0);
  EXPECT_EQ(right.At(1, 0), 0);
  EXPECT_EQ(LeftRightCheck(&w, right, 0, 0), 1);
  EXPECT_FALSE(IsValid(w.index.At(2, 0)));
  EXPECT_TRUE(IsValid(w.index.At(3, 0)));
}

}  // namespace
}  // namespace dimkit::matching
