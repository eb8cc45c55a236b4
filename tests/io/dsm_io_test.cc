#include "io/dsm_io.h"

#include <cmath>

#include <gtest/gtest.h>

#include "io/raster_io.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

TEST(DsmIo, CrsNamesAndKinds) {
  const std::string utm = CrsWkt("EPSG:32631", "--crs");
  EXPECT_EQ(CrsName(utm), "EPSG:32631");
  EXPECT_FALSE(CrsIsGeographic(utm));
  EXPECT_TRUE(CrsIsGeographic(CrsWkt("EPSG:4326", "--crs")));
  EXPECT_TRUE(SameCrs(utm, CrsWkt("+proj=utm +zone=31 +datum=WGS84 +units=m +no_defs", "x")));
  EXPECT_FALSE(SameCrs(utm, CrsWkt("EPSG:32632", "x")));
  EXPECT_EQ(CrsWkt("", "--crs"), "");
  EXPECT_INPUT_ERROR(CrsWkt("EPSG:not-a-code", "--lidar-crs"), "--lidar-crs");
}

TEST(DsmIo, PointTransformsAreExactOrRefused) {
  const std::string utm31 = CrsWkt("EPSG:32631", "a"), wgs = CrsWkt("EPSG:4326", "b");
  EXPECT_EQ(MakePointTransform(utm31, utm31, "same"), nullptr);
  EXPECT_EQ(MakePointTransform("", "", "local"), nullptr);
  EXPECT_INPUT_ERROR(MakePointTransform(utm31, "", "the maps to the grid"), "the maps to the grid");
  const auto t = MakePointTransform(wgs, utm31, "test");
  ASSERT_NE(t, nullptr);
  // 3 E on the equator is UTM 31's central meridian: 500 000 E, 0 N.
  double xyz[6] = {3, 0, 10, 3.001, 0.001, 10};
  t->Transform(2, xyz);
  EXPECT_NEAR(xyz[0], 500000, 1e-6);
  EXPECT_NEAR(xyz[1], 0, 1e-6);
  EXPECT_NEAR(xyz[2], 10, 1e-9);
  EXPECT_NEAR(xyz[3], 500000 + 111.3, 0.5);  // ~111 m per milli-degree of longitude there
  EXPECT_NE(t->Describe().find("EPSG:4326"), std::string::npos);
  // Heights above NGF-IGN69 into ellipsoidal ones need IGN's grid: a ballpark step otherwise.
  EXPECT_INPUT_ERROR(MakePointTransform(CrsWkt("EPSG:2154+5720", "c"), CrsWkt("EPSG:4979", "d"), "ngf"), "ngf",
                     "ballpark");
}

TEST(DsmIo, WarpToGridAndGeoidUndulations) {
  testing::ScratchDir dir;
  // A plane in UTM 31 (z = 100 + 0.01 x' - 0.02 y', local x', y'), on 1 m cells.
  RasterF plane(200, 200);
  for (int j = 0; j < 200; ++j)
    for (int i = 0; i < 200; ++i) plane.At(i, j) = float(100 + 0.01 * i - 0.02 * j);
  GeoReference g;
  g.transform = {500000, 1, 0, 4800000, 0, -1};
  g.crs_wkt = CrsWkt("EPSG:32631", "x");
  plane.SetGeo(g);
  WriteFloatGeoTiff(dir.Path("plane.tif"), plane);
  // The same ground in UTM 32 (a neighbouring zone: a real reprojection), 2 m cells.
  MapGrid target;
  target.crs_wkt = CrsWkt("EPSG:32632", "y");
  double c[3] = {500100, 4799900, 0};
  MakePointTransform(g.crs_wkt, target.crs_wkt, "t")->Transform(1, c);
  target.x0 = c[0] - 40, target.y0 = c[1] + 40, target.resolution = 2, target.width = 40, target.height = 40;
  const RasterF w = WarpToGrid(dir.Path("plane.tif"), target);
  ASSERT_EQ(w.Width(), 40);
  // At the grid's centre the warped value is the plane's at the same ground point.
  const auto back = MakePointTransform(target.crs_wkt, g.crs_wkt, "b");
  double p[3] = {target.CentreX(20), target.CentreY(20), 0};
  back->Transform(1, p);
  const double expected = 100 + 0.01 * (p[0] - 500000 - 0.5) - 0.02 * (4800000 - p[1] - 0.5);
  EXPECT_NEAR(w.At(20, 20), expected, 1e-3);

  // A geoid grid in degrees: N = 40 + lon.
  RasterF n(20, 20);
  for (int j = 0; j < 20; ++j)
    for (int i = 0; i < 20; ++i) n.At(i, j) = float(40 + (0.25 + 0.5 * i));  // the centre of column i is at 0.25 + 0.5 i E
  GeoReference gg;
  gg.transform = {0, 0.5, 0, 50, 0, -0.5};
  gg.crs_wkt = CrsWkt("EPSG:4326", "z");
  n.SetGeo(gg);
  WriteFloatGeoTiff(dir.Path("geoid.tif"), n);
  const GeoidGrid geoid(dir.Path("geoid.tif"), g.crs_wkt);
  MapGrid small;
  small.crs_wkt = g.crs_wkt;
  small.x0 = 500000, small.y0 = 4800000, small.resolution = 100, small.width = 3, small.height = 3;
  const RasterF u = geoid.UndulationOn(small);
  double q[3] = {small.CentreX(1), small.CentreY(1), 0};
  MakePointTransform(g.crs_wkt, gg.crs_wkt, "q")->Transform(1, q);
  EXPECT_NEAR(u.At(1, 1), 40 + q[0], 1e-4);  // bilinear on a plane in longitude is exact
}

}  // namespace
}  // namespace dimkit::io
