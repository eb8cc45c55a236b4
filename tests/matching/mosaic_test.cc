// Joining tiles: core takes each pixel from its owner, feather blends across the margins.
#include <gtest/gtest.h>

#include "matching/mosaic.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

TEST(JoinTiles, CoreTakesTheOwnerFeatherBlendsTheMargin) {
  // A 20 x 4 image in two tiles of 10 columns, each region 4 columns wider inwards.
  RasterF left(14, 4, 1.0f), right(14, 4, 3.0f);
  left.At(13, 0) = kInvalidDepth;
  const std::vector<MosaicTile> tiles = {{{0, 0, 10, 4, 0, 0, 14, 4}, 4, &left},
                                         {{10, 0, 10, 4, 6, 0, 14, 4}, 4, &right}};
  MosaicOptions o;
  Mosaic m = JoinTiles(tiles, 20, 4, o);
  EXPECT_EQ(m.owned, 80);
  EXPECT_EQ(m.overlaps, 0);
  EXPECT_FLOAT_EQ(m.value.At(9, 2), 1.0f);
  EXPECT_FLOAT_EQ(m.value.At(10, 2), 3.0f);

  o.blend = Blend::kFeather;
  m = JoinTiles(tiles, 20, 4, o);
  // Outside the shared columns 6-13 each tile alone; inside, weights ramp towards each region's
  // inner edge, so the value rises from 1 to 3 across them.
  EXPECT_FLOAT_EQ(m.value.At(2, 1), 1.0f);
  EXPECT_FLOAT_EQ(m.value.At(17, 1), 3.0f);
  EXPECT_GT(m.value.At(9, 1), 1.0f);
  EXPECT_LT(m.value.At(9, 1), m.value.At(11, 1));
  EXPECT_LT(m.value.At(11, 1), 3.0f);
  EXPECT_FLOAT_EQ(m.value.At(13, 0), 3.0f) << "an invalid value gives no weight";

  // Two tiles owning the same pixels: counted, the later kept.
  m = JoinTiles({tiles[0], tiles[0]}, 20, 4, MosaicOptions());
  EXPECT_EQ(m.overlaps, 40);
  EXPECT_FALSE(IsValid(m.value.At(15, 0)));
  EXPECT_INPUT_ERROR(ParseBlend("median"), "--blend");
  EXPECT_EQ(ToString(ParseBlend("feather")), "feather");
}

}  // namespace
}  // namespace dimkit::matching
