#include "gt/densify.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "gt/selection.h"

namespace dimkit::gt {
namespace {

// Pinhole f = 1000, camera at the origin looking down +z. A tilted plane z = 50 + 0.02 x_world
// has 1/z affine in (u, v): inverse-depth interpolation must reproduce it exactly.
TEST(Densify, TiltedPlaneIsExactWithInverseDepth) {
  const double f = 1000, cx = 99.5;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> pu(0, 199), pv(0, 159);
  ProjectedPoints p;
  auto depth_at = [&](double u, double /*v*/) {
    // x_world = z (u - cx) / f; z = 50 + 0.02 x  ->  z = 50 / (1 - 0.02 (u - cx) / f)
    return 50.0 / (1 - 0.02 * (u - cx) / f);
  };
  for (int i = 0; i < 3000; ++i) {
    const float u = pu(rng), v = pv(rng);
    const double z = depth_at(u, v);
    p.Push(u, v, static_cast<float>(z), static_cast<float>(z), 2);
  }
  const std::vector<uint8_t> keep(p.Size(), 1);
  const SparseDepth s = SelectClosest(p, keep, 200, 160, 1 / f, SelectionOptions());
  const DenseDepth d = Densify(p, s, 1 / f, false, DensifyOptions());
  int checked = 0;
  for (int v = 0; v < 160; ++v)
    for (int u = 0; u < 200; ++u) {
      if (d.source.At(u, v) != 2) continue;
      EXPECT_NEAR(d.value.At(u, v), depth_at(u, v), 2e-5) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 20000);
}

// A wide image is triangulated in 8 strips (in parallel, their CGAL arenas passing chunks from
// one strip to the next): across the seams the plane is as exact as inside a strip, and no pixel
// between two strips is left empty.
TEST(Densify, StripSeamsAreInvisible) {
  const double f = 1000, cx = 1199.5;
  const int w = 2400, h = 48;
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> jitter(-0.4f, 0.4f);
  ProjectedPoints p;
  auto depth_at = [&](double u) { return 50.0 / (1 - 0.02 * (u - cx) / f); };
  for (int v = 0; v < h; v += 2)
    for (int u = 0; u < w; u += 2) {
      const float pu = u + 0.5f + jitter(rng), pv = v + 0.5f + jitter(rng);
      const double z = depth_at(pu);
      p.Push(pu, pv, static_cast<float>(z), static_cast<float>(z), 2);
    }
  const std::vector<uint8_t> keep(p.Size(), 1);
  const SparseDepth s = SelectClosest(p, keep, w, h, 1 / f, SelectionOptions());
  const DenseDepth d = Densify(p, s, 1 / f, false, DensifyOptions());
  for (int v = 2; v < h - 2; ++v)
    for (int u = 2; u < w - 2; ++u) {
      ASSERT_TRUE(IsValid(d.value.At(u, v))) << u << "," << v;
      if (d.source.At(u, v) == 2) {
        ASSERT_NEAR(d.value.At(u, v), depth_at(u), 2e-5) << u << "," << v;
      }
    }
}

// Points in a margin around the image are triangulated with the rest: with a margin the dense GT
// reaches every border pixel, without it the outermost band stays empty.
TEST(Densify, MarginPointsCarryTrianglesToTheBorder) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> jitter(-0.5f, 0.5f);
  ProjectedPoints p;  // a jittered 2 px grid from 8 px outside the image
  for (int y = -4; y < 44; ++y)
    for (int x = -4; x < 54; ++x) p.Push(2 * x + jitter(rng), 2 * y + jitter(rng), 50, 50, 2);
  const std::vector<uint8_t> keep(p.Size(), 1);
  auto border_valid = [&](int margin) {
    const SparseDepth s = SelectClosest(p, keep, 100, 80, 1e-3, SelectionOptions(), margin);
    EXPECT_EQ(s.ImageWidth(), 100);
    EXPECT_EQ(s.Cropped().Height(), 80);
    const DenseDepth d = Densify(p, s, 1e-3, false, DensifyOptions());
    EXPECT_EQ(d.value.Width(), 100);
    int n = 0;
    for (int u = 0; u < 100; ++u) n += IsValid(d.value.At(u, 0)) + IsValid(d.value.At(u, 79));
    for (int v = 0; v < 80; ++v) n += IsValid(d.value.At(0, v)) + IsValid(d.value.At(99, v));
    return n;
  };
  EXPECT_EQ(border_valid(8), 360);
  EXPECT_LT(border_valid(0), 330);
}

// A plane with a 20 px hole in its points: the hole's triangles are too long. With a rim they
// fill the pixels near their vertices, never the hole's middle; without, nothing of the hole.
TEST(Densify, RimFillsOnlyNearVertices) {
  ProjectedPoints p;
  for (int y = 0; y < 60; y += 2)
    for (int x = 0; x < 80; x += 2)
      if (std::hypot(x - 40, y - 30) > 10) p.Push(x + 0.3f, y + 0.3f, 50, 50, 2);
  const std::vector<uint8_t> keep(p.Size(), 1);
  const SparseDepth s = SelectClosest(p, keep, 80, 60, 1e-3, SelectionOptions());
  DensifyOptions o;
  const DenseDepth none = Densify(p, s, 1e-3, false, o);
  o.rim_spacings = 1.0;
  const DenseDepth rim = Densify(p, s, 1e-3, false, o);
  int hole_none = 0, hole_rim = 0;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x) {
      const double r = std::hypot(x - 40.3, y - 30.3);
      if (r >= 9.5) continue;
      hole_none += IsValid(none.value.At(x, y));
      hole_rim += IsValid(rim.value.At(x, y));
      if (r < 7) {
        EXPECT_FALSE(IsValid(rim.value.At(x, y))) << x << "," << y;  // > 2 px from any point
      }
      if (IsValid(rim.value.At(x, y))) {
        EXPECT_NEAR(rim.value.At(x, y), 50, 1e-4);
      }
    }
  EXPECT_EQ(hole_none, 0);
  EXPECT_GT(hole_rim, 20);
}

// Two surfaces side by side, 10 m apart in depth: no pixel may take a value in between.
TEST(Densify, NoTriangleBridgesADiscontinuity) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> pu(0, 199), pv(0, 99);
  ProjectedPoints p;
  for (int i = 0; i < 2500; ++i) {
    const float u = pu(rng), v = pv(rng);
    const float z = u < 100 ? 40.0f : 50.0f;
    p.Push(u, v, z, z, 2);
  }
  const std::vector<uint8_t> keep(p.Size(), 1);
  const SparseDepth s = SelectClosest(p, keep, 200, 100, 1e-3, SelectionOptions());
  const DenseDepth d = Densify(p, s, 1e-3, false, DensifyOptions());
  EXPECT_GT(d.rejected_jump, 0u);
  for (float z : d.value.Vector())
    if (IsValid(z)) {
      EXPECT_TRUE(std::abs(z - 40) < 1e-4 || std::abs(z - 50) < 1e-4) << z;
    }
}

// The same two surfaces: across the discontinuity, pixels within the edge-fill radius of a point
// take that point's surface (the nearest point's), farther ones stay empty; without edge fill
// the jump triangles leave their pixels empty.
TEST(Densify, EdgeFillTakesTheNearestPointsSurface) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> pu(0, 199), pv(0, 99);
  ProjectedPoints p;
  for (int i = 0; i < 1200; ++i) {
    const float u = pu(rng), v = pv(rng);
    if (std::abs(u - 100) < 3) continue;  // a gap along the edge, as at a roof's border
    const float z = u < 100 ? 40.0f : 50.0f;
    p.Push(u, v, z, z, 2);
  }
  const std::vector<uint8_t> keep(p.Size(), 1);
  const SparseDepth s = SelectClosest(p, keep, 200, 100, 1e-3, SelectionOptions());
  DensifyOptions o;
  o.edge_fill_spacings = 0;
  const DenseDepth off = Densify(p, s, 1e-3, false, o);
  o.edge_fill_spacings = 1;
  const DenseDepth on = Densify(p, s, 1e-3, false, o);
  const double radius = 1 * std::sqrt(200.0 * 100.0 / s.selected);
  int gap_off = 0, gap_on = 0;
  for (int v = 0; v < 100; ++v)
    for (int u = 98; u <= 101; ++u) {  // no point rounds to these columns
      gap_off += IsValid(off.value.At(u, v));
      if (!IsValid(on.value.At(u, v))) continue;
      ++gap_on;
      // The nearest point decides the value, and lies within the radius.
      double best = 1e9, z = 0;
      for (size_t i = 0; i < p.Size(); ++i) {
        const double d = std::hypot(p.u[i] - u, p.v[i] - v);
        if (d < best) { best = d; z = p.value[i]; }
      }
      EXPECT_LE(best, radius + 1e-6) << u << "," << v;
      EXPECT_FLOAT_EQ(on.value.At(u, v), z) << u << "," << v;
    }
  EXPECT_EQ(gap_off, 0);
  EXPECT_GT(gap_on, 100);  // of 400
}

}  // namespace
}  // namespace dimkit::gt
