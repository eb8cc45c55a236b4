#include "eval/masks.h"

#include <gtest/gtest.h>

#include "eval/resample.h"
#include "eval/visualize.h"

namespace dimkit::eval {
namespace {

TEST(Masks, DiscontinuityBandAroundAStep) {
  RasterF g(20, 5, 10.0f);
  for (int v = 0; v < 5; ++v)
    for (int u = 10; u < 20; ++u) g.At(u, v) = 20.0f;  // a 10 m step between u = 9 and 10
  const Mask m = DiscontinuityMask(g, 1.0, 2);
  EXPECT_EQ(m.At(9, 2), 255);
  EXPECT_EQ(m.At(10, 2), 255);
  EXPECT_EQ(m.At(7, 2), 255);   // within the radius of 2
  EXPECT_EQ(m.At(6, 2), 0);
  EXPECT_EQ(m.At(12, 2), 255);
  EXPECT_EQ(m.At(13, 2), 0);
  EXPECT_EQ(DiscontinuityMask(g, 15.0, 2).At(9, 2), 0);  // below the jump threshold
}

TEST(Masks, TexturelessWhereTheImageIsFlat) {
  RasterF im(30, 10, 100.0f);
  for (int v = 0; v < 10; ++v)
    for (int u = 15; u < 30; ++u) im.At(u, v) = ((u + v) % 2) ? 50.0f : 150.0f;
  const Mask m = TexturelessMask(im, 4, 4.0);
  EXPECT_EQ(m.At(3, 5), 255);
  EXPECT_EQ(m.At(25, 5), 0);
  EXPECT_EQ(Complement(m).At(3, 5), 0);
}

TEST(Resample, IdentityShiftAndNodata) {
  RasterF src(4, 4);
  for (int v = 0; v < 4; ++v)
    for (int u = 0; u < 4; ++u) src.At(u, v) = static_cast<float>(u + 10 * v);
  const std::array<double, 6> gt = {100, 1, 0, 200, 0, -1};
  const RasterF same = ResampleBilinear(src, gt, gt, 4, 4);
  EXPECT_EQ(same.Vector(), src.Vector());
  // Target shifted by half a pixel east: values halfway between columns.
  const RasterF half = ResampleBilinear(src, gt, {100.5, 1, 0, 200, 0, -1}, 3, 4);
  EXPECT_NEAR(half.At(0, 0), 0.5, 1e-6);
  EXPECT_NEAR(half.At(1, 2), 21.5, 1e-6);
  src.At(1, 0) = kInvalidDepth;  // nodata-aware: the valid neighbour alone
  const RasterF nd = ResampleBilinear(src, gt, {100.5, 1, 0, 200, 0, -1}, 3, 4);
  EXPECT_NEAR(nd.At(0, 0), 0.0, 1e-6);
  // Outside the source: NaN.
  EXPECT_FALSE(IsValid(ResampleBilinear(src, gt, {90, 1, 0, 200, 0, -1}, 2, 2).At(0, 0)));
}

TEST(Visualize, ErrorColoursAndHillshade) {
  RasterF p(3, 1), g(3, 1, 0.0f);
  p.At(0, 0) = -1; p.At(1, 0) = 0; p.At(2, 0) = kInvalidDepth;
  const auto rgb = ErrorColorMap(p, g, nullptr, 1.0);
  EXPECT_EQ(rgb[0], 33);   // saturated blue
  EXPECT_EQ(rgb[5], 255);  // white at zero
  EXPECT_EQ(rgb[6], 128);  // grey where invalid
  RasterF flat(8, 8, 50.0f);
  const Image8 h = Hillshade(flat, 0.1, true);
  EXPECT_EQ(h.At(4, 4), h.At(2, 2));  // a flat map shades uniformly
  EXPECT_GT(h.At(4, 4), 0);
}

}  // namespace
}  // namespace dimkit::eval
