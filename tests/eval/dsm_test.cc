// eval/dsm.h and eval/dsm_coregistration.h on constructed data with known answers.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/camera.h"
#include "core/error.h"
#include "core/map_grid.h"
#include "eval/dsm.h"
#include "eval/dsm_coregistration.h"
#include "eval/metrics.h"
#include "eval/resample.h"
#include "tests/test_util.h"

namespace dimkit::eval {
namespace {

TEST(MapGrid, CellsPartitionTheBoundsCornerConvention) {
  MapGrid g;
  g.x0 = 100, g.y0 = 200, g.resolution = 2, g.width = 3, g.height = 2;
  EXPECT_EQ(g.CellOf(100, 200), 0);          // the outer corner belongs to the top-left cell
  EXPECT_EQ(g.CellOf(101.999, 199), 0);
  EXPECT_EQ(g.CellOf(102, 199), 1);          // a column's west edge belongs to it
  EXPECT_EQ(g.CellOf(100, 198), 3);          // a row's north edge belongs to it
  EXPECT_EQ(g.CellOf(105.999, 196.001), 5);
  EXPECT_EQ(g.CellOf(106, 199), -1);         // the east edge is outside
  EXPECT_EQ(g.CellOf(100, 196), -1);         // and the south one
  EXPECT_EQ(g.CellOf(99.999, 199), -1);
  EXPECT_EQ(g.CellOf(NAN, 199), -1);
  EXPECT_DOUBLE_EQ(g.CentreX(0), 101);
  EXPECT_DOUBLE_EQ(g.CentreY(1), 197);
  EXPECT_DOUBLE_EQ(g.ColumnOf(101), 0);
  EXPECT_DOUBLE_EQ(g.RowOf(197), 1);
  const auto t = g.Geo().transform;
  EXPECT_EQ(t[0], 100);
  EXPECT_EQ(t[3], 200);
  EXPECT_EQ(t[5], -2);
}

// A LAS tile's bounds are its points' own extremes, often on a multiple of the cell size: the
// grid of the data's extent must give the points on its east and south edges a cell too.
TEST(MapGrid, ContainingHoldsThePointsOnEveryEdge) {
  const MapGrid g = MapGrid::Containing(0, 0, 10, 10, 1.0, "");
  EXPECT_EQ(g.x0, 0);
  EXPECT_EQ(g.y0, 10);
  for (double x : {0.0, 10.0})
    for (double y : {0.0, 10.0}) EXPECT_GE(g.CellOf(x, y), 0) << x << ", " << y;
  const MapGrid box = MapGrid::FromBounds(0, 0, 10, 10, 1.0, "");
  EXPECT_LT(box.CellOf(10, 5), 0);  // the half-open box the premise is about
  EXPECT_LT(box.CellOf(5, 0), 0);
  // Awkward resolutions and large coordinates, where rounding decides.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 2000; ++k) {
    const double r = 0.1 + 0.01 * (k % 37), x = 6.5e5 + 1e4 * u(rng), y = 6.8e6 + 1e4 * u(rng);
    const double x1 = std::round((x + 50 * std::abs(u(rng))) / r) * r, y1 = std::round(y / r) * r;  // on multiples
    const MapGrid c = MapGrid::Containing(std::min(x, x1), std::min(y, y1), std::max(x, x1), std::max(y, y1), r, "");
    ASSERT_GE(c.CellOf(std::max(x, x1), std::min(y, y1)), 0) << k;
    ASSERT_GE(c.CellOf(std::min(x, x1), std::max(y, y1)), 0) << k;
  }
  const MapGrid one = MapGrid::Containing(3.2, 4.7, 3.2, 4.7, 0.5, "");  // a single point
  EXPECT_EQ(one.Cells(), 1);
}

TEST(MapGrid, FromBoundsSnapsToTheResolutionsMultiples) {
  const MapGrid g = MapGrid::FromBounds(10.3, 20.1, 19.9, 25.0, 1.0, "");
  EXPECT_EQ(g.x0, 10);
  EXPECT_EQ(g.y0, 25);
  EXPECT_EQ(g.width, 10);
  EXPECT_EQ(g.height, 5);
  const MapGrid h = MapGrid::FromBounds(0, 0, 4, 4, 0.5, "");
  EXPECT_EQ(h.width, 8);
  EXPECT_EQ(h.height, 8);
  EXPECT_INPUT_ERROR(MapGrid::FromBounds(0, 0, 0, 4, 1, ""), "bounds");
  EXPECT_INPUT_ERROR(MapGrid::FromBounds(0, 0, 1e6, 1e6, 0.001, ""), "cells", "--resolution");
  GeoReference rotated{{0, 1, 0.1, 0, 0, -1}, ""};
  EXPECT_INPUT_ERROR(MapGrid::FromGeo(rotated, 4, 4, "x.tif"), "x.tif", "north-up");
  GeoReference oblong{{0, 1, 0, 0, 0, -2}, ""};
  EXPECT_INPUT_ERROR(MapGrid::FromGeo(oblong, 4, 4, "y.tif"), "y.tif", "square");
}

class RasterizerVsNaive : public ::testing::TestWithParam<CellStatistic> {};

TEST_P(RasterizerVsNaive, EqualsTheDefinitionsOnEveryCell) {
  MapGrid g;
  g.x0 = 5000, g.y0 = 7000, g.resolution = 0.5, g.width = 37, g.height = 23;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(4999, 5000 + 0.5 * 38), uy(7000 - 0.5 * 24, 7001), uz(100, 130);
  std::vector<double> x, y, z;
  for (int k = 0; k < 20000; ++k) {
    x.push_back(ux(rng));
    y.push_back(uy(rng));
    z.push_back(uz(rng));
  }
  // Points exactly on cell edges and corners, and NaN.
  for (int k = 0; k < 40; ++k) {
    x.push_back(5000 + 0.5 * (k % 38));
    y.push_back(7000 - 0.5 * (k % 24));
    z.push_back(100 + k);
  }
  x.push_back(5001), y.push_back(6999), z.push_back(NAN);
  DsmRasterizer r(g, GetParam());
  // In three parts, as a stream arrives.
  const size_t n = x.size(), a = n / 3, b = 2 * n / 3;
  r.Add(x.data(), y.data(), z.data(), a);
  r.Add(x.data() + a, y.data() + a, z.data() + a, b - a);
  std::vector<double> xyz;
  for (size_t k = b; k < n; ++k) xyz.insert(xyz.end(), {x[k], y[k], z[k]});
  r.AddInterleaved(xyz.data(), n - b);
  const DsmRasters fast = r.Finish();
  const DsmRasters naive = RasterizeNaive(g, GetParam(), x, y, z);
  int64_t cells = 0, points = 0;
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) {
      ASSERT_EQ(IsValid(fast.height.At(i, j)), IsValid(naive.height.At(i, j))) << i << "," << j;
      ASSERT_EQ(fast.count.At(i, j), naive.count.At(i, j)) << i << "," << j;
      points += static_cast<int64_t>(naive.count.At(i, j));
      if (!IsValid(naive.height.At(i, j))) continue;
      ++cells;
      EXPECT_NEAR(fast.height.At(i, j), naive.height.At(i, j), 2e-5) << i << "," << j;
      EXPECT_NEAR(fast.spread.At(i, j), naive.spread.At(i, j), 2e-3) << i << "," << j;
    }
  EXPECT_EQ(cells, g.Cells());  // ~20 points a cell: every cell is hit
  EXPECT_GT(points, 15000);
  EXPECT_LT(points, 20040);     // the points outside the grid are not counted
  ASSERT_TRUE(fast.height.Geo().has_value());
  EXPECT_EQ(fast.height.Geo()->transform[0], 5000);
}

INSTANTIATE_TEST_SUITE_P(AllStatistics, RasterizerVsNaive,
                         ::testing::Values(CellStatistic::kMedian, CellStatistic::kMax, CellStatistic::kMin,
                                           CellStatistic::kMean));

TEST(Rasterizer, MedianOfAnEvenCountIsTheMeanOfTheMiddleTwo) {
  MapGrid g;
  g.resolution = 1, g.width = 1, g.height = 1, g.x0 = 0, g.y0 = 1;
  DsmRasterizer r(g, CellStatistic::kMedian);
  const double x[4] = {0.1, 0.2, 0.3, 0.4}, y[4] = {0.5, 0.5, 0.5, 0.5}, z[4] = {4, 1, 3, 10};
  r.Add(x, y, z, 4);
  const auto d = r.Finish();
  EXPECT_FLOAT_EQ(d.height.At(0, 0), 3.5f);
  EXPECT_FLOAT_EQ(d.count.At(0, 0), 4);
  EXPECT_EQ(ParseCellStatistic("max", "--statistic"), CellStatistic::kMax);
  EXPECT_INPUT_ERROR(ParseCellStatistic("highest", "--statistic"), "--statistic", "highest", "median");
}

TEST(PointFilter, ClassesReturnsAndNoise) {
  PointFilter f;
  EXPECT_TRUE(f.Keep(2, 1, 1));
  EXPECT_FALSE(f.Keep(7, 1, 1));   // noise out by default
  EXPECT_FALSE(f.Keep(18, 1, 1));
  f.drop_noise = false;
  EXPECT_TRUE(f.Keep(7, 1, 1));
  f.returns = PointFilter::Return::kFirst;
  EXPECT_FALSE(f.Keep(2, 2, 3));
  EXPECT_TRUE(f.Keep(2, 0, 0));    // unknown return numbers pass
  f.returns = PointFilter::Return::kLast;
  EXPECT_TRUE(f.Keep(2, 3, 3));
  EXPECT_FALSE(f.Keep(2, 1, 3));
  f.returns = PointFilter::Return::kAny;
  f.classes = {2};
  EXPECT_FALSE(f.Keep(6, 1, 1));
  PointChunk c;
  c.PushBack(0, 0, 1, 2);
  c.PushBack(1, 0, 2, 6);
  c.PushBack(2, 0, 3, 2);
  EXPECT_EQ(FilterChunk(f, &c), 2u);
  EXPECT_EQ(c.x[1], 2);
  EXPECT_EQ(c.classification.size(), 2u);
}

TEST(FillSmallHoles, FillsEnclosedSmallHolesOnly) {
  RasterF z(20, 12);
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 20; ++i) z.At(i, j) = static_cast<float>(10 + 0.5 * i - 0.25 * j);
  RasterF h = z;
  for (int j = 4; j < 6; ++j)
    for (int i = 3; i < 6; ++i) h.At(i, j) = kInvalidDepth;  // 3 x 2, enclosed
  for (int j = 3; j < 9; ++j)
    for (int i = 10; i < 16; ++i) h.At(i, j) = kInvalidDepth;  // 6 x 6, too large for a gap of 3
  h.At(0, 7) = kInvalidDepth;                                   // on the border
  EXPECT_EQ(FillSmallHoles(&h, 3), 6);
  for (int j = 4; j < 6; ++j)
    for (int i = 3; i < 6; ++i) EXPECT_NEAR(h.At(i, j), z.At(i, j), 1e-4) << i << "," << j;  // exact on a plane
  EXPECT_FALSE(IsValid(h.At(12, 5)));
  EXPECT_FALSE(IsValid(h.At(0, 7)));
  RasterF flat(8, 8, 5.f);
  flat.At(4, 4) = kInvalidDepth;
  EXPECT_EQ(FillSmallHoles(&flat, 1), 1);
  EXPECT_FLOAT_EQ(flat.At(4, 4), 5.f);  // constant stays exact
  EXPECT_EQ(FillSmallHoles(&flat, 0), 0);
}

TEST(SlopeAspect, PlanesGiveTheirSlopeAndDownhillBearing) {
  // z = a x_east + b y_north on a north-up grid (row j is y = -j r).
  const double r = 2;
  auto plane = [&](double a, double b) {
    RasterF z(9, 9);
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 9; ++i) z.At(i, j) = static_cast<float>(a * i * r + b * (-j * r));
    return z;
  };
  RasterF s, asp;
  SlopeAspect(plane(-0.1, 0), r, &s, &asp);  // falls to the east: faces east
  EXPECT_NEAR(s.At(4, 4), std::atan(0.1) * 180 / M_PI, 1e-4);
  EXPECT_NEAR(asp.At(4, 4), M_PI / 2, 1e-5);
  EXPECT_FALSE(IsValid(s.At(0, 4)));  // border
  SlopeAspect(plane(0, 1), r, &s, &asp);  // rises to the north: faces south
  EXPECT_NEAR(s.At(4, 4), 45, 1e-4);
  EXPECT_NEAR(asp.At(4, 4), M_PI, 1e-5);
  SlopeAspect(plane(0.2, 0.2), r, &s, &asp);  // rises to the north-east: faces south-west
  EXPECT_NEAR(asp.At(4, 4), 5 * M_PI / 4, 1e-5);
}

// A hilly reference with every aspect, and a DSM made from it moved by a known shift.
double Terrain(double x, double y) {
  return 300 + 25 * std::exp(-((x - 60) * (x - 60) + (y - 50) * (y - 50)) / 700.0) +
         15 * std::exp(-((x - 140) * (x - 140) + (y - 130) * (y - 130)) / 400.0) + 3 * std::sin(x / 9.0) +
         2 * std::cos(y / 7.0) + 0.05 * x;
}

RasterF Sampled(const MapGrid& g, double sx, double sy, double sz) {
  RasterF d(g.width, g.height);
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i)
      d.At(i, j) = static_cast<float>(Terrain(g.CentreX(i) - sx, g.CentreY(j) - sy) + sz);
  return d;
}

TEST(NuthKaab, RecoversAKnownShiftToATenthOfACell) {
  MapGrid ref_grid;
  ref_grid.x0 = 0, ref_grid.y0 = 200, ref_grid.resolution = 1, ref_grid.width = 200, ref_grid.height = 200;
  const RasterF ref = Sampled(ref_grid, 0, 0, 0);
  // The evaluated DSM on its own, offset grid of 1.25 m cells: D(x, y) = R(x - 2.4, y + 1.3) + 0.7.
  MapGrid dg;
  dg.x0 = -3.3, dg.y0 = 203.1, dg.resolution = 1.25, dg.width = 170, dg.height = 170;
  const double sx = 2.4, sy = -1.3, sz = 0.7;
  const RasterF d = Sampled(dg, sx, sy, sz);
  // eval --dsm's own sampler: the DSM read from its grid at each shift.
  const auto sample = ShiftedSampler(d, dg.Geo().transform, ref_grid);
  const NuthKaabResult r = NuthKaab(sample, ref, ref_grid.resolution, NuthKaabOptions{});
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.stop, "converged");
  EXPECT_NEAR(r.dx, sx, 0.1);
  EXPECT_NEAR(r.dy, sy, 0.1);
  EXPECT_NEAR(r.dz, sz, 0.05);
  EXPECT_GT(r.nmad_before, 5 * r.nmad_after);
  EXPECT_GE(r.iterations.size(), 2u);
  // The iterations after the first step bring the shift closer (the linearisation holds only near
  // the answer), and the misfit down.
  const double first = std::hypot(r.iterations.front().dx - sx, r.iterations.front().dy - sy);
  EXPECT_LT(std::hypot(r.dx - sx, r.dy - sy), first);
  EXPECT_GT(r.iterations.front().nmad, 2 * r.iterations.back().nmad);
}

// dz and the NMADs of the co-registration are core/statistics' median and NMAD, the figures
// plain eval reports: on an even number of cells, the mean of the two middle values, not the
// upper one. The sampler here ignores the shift, so dh is the same raster at every step.
TEST(NuthKaab, DzAndNmadAreEvalsMedianAndNmad) {
  MapGrid g;
  g.x0 = 0, g.y0 = 100, g.resolution = 1, g.width = 100, g.height = 100;
  const RasterF ref = Sampled(g, 0, 0, 0);
  RasterF d = ref;
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.4f, 0.3f);
  for (float& v : d.Vector()) v += std::round(noise(rng) * 8) / 8;  // ties: the middle two differ often
  d.At(0, 0) = kInvalidDepth;  // 9999 valid cells
  d.At(1, 0) = kInvalidDepth;  // 9998: an even count
  const NuthKaabResult r = NuthKaab([&](double, double) { return d; }, ref, g.resolution, NuthKaabOptions{});
  EvalOptions o;
  o.gsd = 1;
  o.threshold = 100;  // every cell an inlier
  MemoryRasterSource ps(&d, "pred"), gs(&ref, "gt");
  const Metrics m = Evaluate(ps, gs, {}, o).Headline();
  ASSERT_EQ(m.n_inliers, 9998);
  EXPECT_NEAR(r.dz, *m.median, 1e-6);
  EXPECT_NEAR(r.nmad_before, *m.nmad, 1e-6);
  EXPECT_NEAR(r.nmad_after, *m.nmad, 1e-6);
}

// A misfit that no shift explains: the sampler ignores the shift, so every step fits the same
// residual and the steps never shrink. The iterations must stop on their own, however many are
// allowed, say why, and keep the shift the first (smallest) step led to; more than the cap is
// refused.
TEST(NuthKaab, StopsWhenTheNmadNoLongerFallsAndCapsTheIterations) {
  MapGrid g;
  g.x0 = 0, g.y0 = 100, g.resolution = 1, g.width = 100, g.height = 100;
  const RasterF ref = Sampled(g, 0, 0, 0);
  const RasterF d = Sampled(g, 1.5, -0.5, 0.2);  // a real shift, but never resampled
  NuthKaabOptions o;
  o.max_iterations = kMaxNuthKaabIterations;
  const NuthKaabResult r = NuthKaab([&](double, double) { return d; }, ref, g.resolution, o);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.stop, "steps_not_shrinking");
  EXPECT_EQ(r.iterations.size(), size_t(kNuthKaabPatience) + 1);
  EXPECT_EQ(r.dx, r.iterations.front().dx);
  EXPECT_EQ(r.dy, r.iterations.front().dy);
  EXPECT_NE(r.StopText().find("circle"), std::string::npos);
  o.max_iterations = kMaxNuthKaabIterations + 1;
  EXPECT_INPUT_ERROR(o.Check(), "--nk-iterations", "1 to 100");
}

TEST(NuthKaab, FlatTerrainIsRefusedWithTheCountsNeeded) {
  RasterF flat(60, 60, 100.f), d(60, 60, 100.5f);
  auto sample = [&](double, double) { return d; };
  NuthKaabOptions o;
  EXPECT_INPUT_ERROR(NuthKaab(sample, flat, 1, o), "Nuth & Kaab needs at least 500 cells", "found 0",
                     "--no-coregister");
  o.max_iterations = 0;
  EXPECT_INPUT_ERROR(NuthKaab(sample, flat, 1, o), "--nk-iterations");
}

TEST(SlopeClasses, PartitionTheValidCellsInDemcomparesPercentClasses) {
  RasterF s(5, 1);
  const float deg[5] = {0, 3, 6, 20, 60};  // 0 %, 5.2 %, 10.5 %, 36 %, 173 %
  for (int i = 0; i < 5; ++i) s.At(i, 0) = deg[i];
  const auto c = SlopeClassMasks(s, {0, 5, 10, 25, 45});
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c[0].first, "slope [0%;5%[");
  EXPECT_EQ(c[4].first, "slope [45%;inf[");
  const int expect[5] = {0, 1, 2, 3, 4};
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 5; ++k) EXPECT_EQ(c[k].second.At(i, 0) > 0, expect[i] == k) << i << " " << k;
  EXPECT_INPUT_ERROR(SlopeClassMasks(s, {0, 10, 5}), "--slope-classes", "increasing");
}

TEST(LiftDepthMap, PixelsReturnToTheSurfaceTheyCameFrom) {
  // A nadir pinhole 100 m above a plane z = 20: depth 80 everywhere.
  const Eigen::Matrix3d R = Eigen::Vector3d(1, -1, -1).asDiagonal();  // x right, y down = south, z down
  PinholeCamera cam(64, 48, 100, 100, 31.5, 23.5, OpenCvDistortion{}, R, {1000, 2000, 100});
  RasterF depth(64, 48, 80.f);
  depth.At(3, 3) = kInvalidDepth;
  std::vector<double> xyz;
  EXPECT_EQ(LiftDepthMap(cam, depth, &xyz), 64u * 48 - 1);
  double zmin = 1e9, zmax = -1e9;
  for (size_t i = 0; i < xyz.size(); i += 3) zmin = std::min(zmin, xyz[i + 2]), zmax = std::max(zmax, xyz[i + 2]);
  EXPECT_NEAR(zmin, 20, 1e-6);
  EXPECT_NEAR(zmax, 20, 1e-6);
  // The principal point's ray is straight down: the pixel at (31.5, 23.5) is not a pixel, but its
  // neighbours straddle (1000, 2000).
  EXPECT_NEAR(xyz[0], 1000 - 31.5 * 0.8, 1e-6);  // u = 0: 31.5 px west at 0.8 m a pixel
  EXPECT_INPUT_ERROR(LiftDepthMap(cam, RasterF(10, 10, 1.f), &xyz), "10 x 10", "64 x 48");
}

}  // namespace
}  // namespace dimkit::eval
