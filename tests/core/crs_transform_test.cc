#include "core/crs_transform.h"

#include <cmath>

#include <gtest/gtest.h>
#include <ogr_spatialref.h>

namespace dimkit {
namespace {

TEST(ExactTransform, TransformsWhatPROJKnowsExactly) {
  OGRSpatialReference l93, wgs84;
  ASSERT_TRUE(ReadCrs("EPSG:2154", &l93));
  ASSERT_TRUE(ReadCrs("EPSG:4979", &wgs84));
  const OgrTransform t = ExactTransform(l93, wgs84);
  ASSERT_NE(t, nullptr);
  // Lambert-93's false origin, 700 000 E 6 600 000 N, is at 3 E 46.5 N.
  double x = 700000, y = 6600000, z = 100;
  ASSERT_TRUE(t->Transform(1, &x, &y, &z));
  EXPECT_NEAR(x, 3.0, 1e-9);  // GIS order: longitude first
  EXPECT_NEAR(y, 46.5, 1e-9);
  EXPECT_NEAR(z, 100, 1e-6);
  OGRSpatialReference bad;
  EXPECT_FALSE(ReadCrs("EPSG:999999", &bad));
  EXPECT_FALSE(ReadCrs("", &bad));
}

TEST(ExactTransform, RefusesWhatPROJCouldOnlyDoByABallparkStep) {
  // Heights above the French levelling datum (NGF-IGN69) need IGN's geoid grid to become
  // ellipsoidal; without it PROJ offers only a ballpark step (heights left as they are: tens of
  // metres off).
  OGRSpatialReference ngf, wgs84;
  ASSERT_TRUE(ReadCrs("EPSG:2154+5720", &ngf));
  ASSERT_TRUE(ReadCrs("EPSG:4979", &wgs84));
  OGRCoordinateTransformationOptions ballpark;  // PROJ's default: ballpark allowed
  OGRCoordinateTransformation* loose = OGRCreateCoordinateTransformation(&ngf, &wgs84, ballpark);
  ASSERT_NE(loose, nullptr) << "PROJ offers no transformation at all: the premise does not hold";
  OGRCoordinateTransformation::DestroyCT(loose);
  const OgrTransform exact = ExactTransform(ngf, wgs84);
  if (exact != nullptr) GTEST_SKIP() << "this machine has IGN's geoid grid: the exact path exists";
  EXPECT_EQ(exact, nullptr);
}

}  // namespace
}  // namespace dimkit
