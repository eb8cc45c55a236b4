// The window filter of point-wise costs: equal to the cell-by-cell reference on envelope
// volumes, and what it is for (less noise on smooth surfaces, no averaging across a grey-level
// edge when guided).
#include <random>

#include <gtest/gtest.h>

#include "matching/cost_filter.h"
#include "matching/sgm.h"

namespace dimkit::matching {
namespace {

// A W x H volume over D hypotheses whose pixels hold random ranges (an envelope).
CostVolume RandomEnvelopeVolume(int W, int H, int D, std::mt19937* rng) {
  Envelope e;
  e.width = W;
  e.height = H;
  e.depth = D;
  e.begin = Raster<int32_t>(W, H);
  e.count = Raster<int32_t>(W, H);
  std::uniform_int_distribution<int> b(0, D - 1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int lo = b(*rng);
      e.begin.At(x, y) = lo;
      e.count.At(x, y) = 1 + std::uniform_int_distribution<int>(0, D - 1 - lo)(*rng);
    }
  CostVolume c(std::move(e));
  std::uniform_int_distribution<int> v(0, kCostScale);
  for (int64_t i = 0; i < c.Cells(); ++i) c.Data()[i] = uint16_t(v(*rng));
  return c;
}

TEST(FilterCosts, EqualsTheReferenceOnEnvelopes) {
  std::mt19937 rng(3);
  const CostVolume c = RandomEnvelopeVolume(23, 17, 12, &rng);
  RasterF guide(23, 17);
  std::uniform_real_distribution<float> g(0, 255);
  for (float& v : guide.Vector()) v = g(rng);
  for (const CostFilterOptions o : {CostFilterOptions{1, 0}, CostFilterOptions{2, 10}, CostFilterOptions{3, 25}}) {
    const CostVolume fast = FilterCosts(c, &guide, o), naive = FilterCostsNaive(c, &guide, o);
    ASSERT_EQ(fast.Cells(), naive.Cells());
    int64_t differ = 0;
    for (int64_t i = 0; i < fast.Cells(); ++i) differ += fast.Data()[i] != naive.Data()[i];
    EXPECT_EQ(differ, 0) << "radius " << o.radius << ", gamma " << o.gamma;
  }
  // Radius 0 is the identity.
  const CostVolume same = FilterCosts(c, nullptr, CostFilterOptions{0, 0});
  for (int64_t i = 0; i < c.Cells(); ++i) ASSERT_EQ(same.Data()[i], c.Data()[i]);
}

// A flat surface at hypothesis 5 whose costs carry per-cell noise as large as the contrast:
// winner-take-all finds it at few pixels, after a 5 x 5 mean at nearly all.
TEST(FilterCosts, RemovesPerPixelNoiseOnASmoothSurface) {
  const int W = 40, H = 30, D = 12;
  CostVolume c(Envelope::Full(W, H, D));
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> noise(0, 0.5f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int d = 0; d < D; ++d) c.Cell(x, y)[d] = QuantiseCost((d == 5 ? 0.4f : 0.6f) + noise(rng));
  auto share_right = [&](const CostVolume& v) {
    SgmOptions o;
    o.subpixel = false;
    const Winners w = SelectWinners(v, 1, o);
    int n = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) n += w.best.At(x, y) == 5;
    return double(n) / (W * H);
  };
  const double before = share_right(c), after = share_right(FilterCosts(c, nullptr, {2, 0}));
  EXPECT_LT(before, 0.7);
  EXPECT_GT(after, 0.97);
}

// Two surfaces side by side, a grey-level edge between them: the left one's match is sharp
// (cost 0 at hypothesis 2), the right one's weak (0.4 at hypothesis 8). A plain 5 x 5 mean drags
// the right pixels next to the edge to the left surface's hypothesis; weighting the neighbours by
// grey-level likeness keeps them.
TEST(FilterCosts, GuideKeepsTheWindowOffTheOtherSideOfAnEdge) {
  const int W = 20, H = 9, D = 10, edge = 10;
  CostVolume c(Envelope::Full(W, H, D));
  RasterF guide(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      guide.At(x, y) = x < edge ? 40.f : 200.f;
      for (int d = 0; d < D; ++d)
        c.Cell(x, y)[d] = x < edge ? QuantiseCost(d == 2 ? 0.f : 1.f) : QuantiseCost(d == 8 ? 0.4f : 1.f);
    }
  SgmOptions o;
  o.subpixel = false;
  const Winners box = SelectWinners(FilterCosts(c, &guide, {2, 0}), 1, o);
  const Winners guided = SelectWinners(FilterCosts(c, &guide, {2, 5}), 1, o);
  EXPECT_EQ(box.best.At(edge, 4), 2) << "the plain mean crosses the edge (the test's premise)";
  for (int x = 0; x < W; ++x) EXPECT_EQ(guided.best.At(x, 4), x < edge ? 2 : 8) << "x " << x;
}

TEST(FilterCosts, OptionsAreChecked) {
  EXPECT_THROW((CostFilterOptions{8, 0}.Check()), InputError);
  EXPECT_THROW((CostFilterOptions{1, -1}.Check()), InputError);
  EXPECT_NO_THROW((CostFilterOptions{2, 20}.Check()));
}

}  // namespace
}  // namespace dimkit::matching
