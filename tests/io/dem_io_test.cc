#include "io/dem_io.h"

#include <cmath>

#include <gtest/gtest.h>

#include "io/dsm_io.h"
#include "io/raster_io.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

// A DEM on 10 m cells of UTM 31, z = 200 + 0.1 x' + 0.05 y' (x', y' from its corner), with a
// void; the scene's world is the same CRS.
std::string WriteDem(const testing::ScratchDir& dir) {
  RasterF dem(50, 40);
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 50; ++i) dem.At(i, j) = float(200 + 0.1 * (10 * i + 5) + 0.05 * (10 * j + 5));
  dem.At(20, 20) = kInvalidDepth;
  GeoReference g;
  g.transform = {500000, 10, 0, 4800000, 0, -10};
  g.crs_wkt = CrsWkt("EPSG:32631", "dem");
  dem.SetGeo(g);
  WriteFloatGeoTiff(dir.Path("dem.tif"), dem);
  return dir.Path("dem.tif");
}

TEST(DemIo, HeightsAreBilinearAndVoidsAreUnknown) {
  testing::ScratchDir dir;
  const auto dem = OpenDem(WriteDem(dir), "", "EPSG:32631");
  const double x = 500000 + 123.4, y = 4800000 - 87.6;
  const std::optional<double> h = dem->HeightAt(x, y);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(*h, 200 + 0.1 * 123.4 + 0.05 * 87.6, 1e-4);  // a plane: bilinear is exact
  // Next to the void (cell 20, 20: x' 200-210, y' 200-210) the height is not known: no
  // interpolation across it (core/bilinear.h, kNanSpreads).
  EXPECT_FALSE(dem->HeightAt(500000 + 203, 4800000 - 203).has_value());
  EXPECT_FALSE(dem->HeightAt(400000, 4800000).has_value());  // outside
}

TEST(DemIo, GeoidUndulationsAreAddedAndErrorsNameTheFile) {
  testing::ScratchDir dir;
  const std::string dem_path = WriteDem(dir);
  RasterF n(40, 40, 47.5f);  // a constant N of 47.5 m over 0-20 E, 30-50 N
  GeoReference gg;
  gg.transform = {0, 0.5, 0, 50, 0, -0.5};
  gg.crs_wkt = CrsWkt("EPSG:4326", "geoid");
  n.SetGeo(gg);
  WriteFloatGeoTiff(dir.Path("geoid.tif"), n);
  const auto plain = OpenDem(dem_path, "", "EPSG:32631");
  const auto with_geoid = OpenDem(dem_path, dir.Path("geoid.tif"), "EPSG:32631");
  const double x = 500000 + 55, y = 4800000 - 55;
  ASSERT_TRUE(plain->HeightAt(x, y) && with_geoid->HeightAt(x, y));
  EXPECT_NEAR(*with_geoid->HeightAt(x, y) - *plain->HeightAt(x, y), 47.5, 1e-4);
  EXPECT_INPUT_ERROR(OpenDem(dir.Path("missing.tif"), "", "EPSG:32631"), "missing.tif");
  EXPECT_INPUT_ERROR(OpenDem(dem_path, "", "EPSG:32631", 100), "dem.tif");  // larger than allowed
}

}  // namespace
}  // namespace dimkit::io
