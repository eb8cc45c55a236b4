#include <cmath>
#include <fstream>
#include <random>

#include <gdal.h>
#include <gdal_alg.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include "core/camera.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {

// A plausible pushbroom RPC over Toulouse: mostly linear, with small height and cross terms
// so that every part of the polynomial is exercised.
RpcCoefficients TestRpc() {
  RpcCoefficients c;
  c.line_off = 5000; c.samp_off = 6000;
  c.lat_off = 43.6; c.long_off = 1.44; c.height_off = 200;
  c.line_scale = 5000; c.samp_scale = 6000;
  c.lat_scale = 0.05; c.long_scale = 0.07; c.height_scale = 500;
  // Term order of RPC00B: 1 L P H LP LH PH L2 P2 H2 PLH L3 LP2 LH2 L2P P3 PH2 L2H P2H H3.
  c.line_num = {0.001, 0.002, -1.01, 0.05, 1e-4, 2e-5, -3e-4, 1e-5, 2e-5, 1e-6,
                1e-7, 1e-6, 2e-7, 1e-7, 3e-7, 1e-6, 2e-7, 1e-7, 1e-7, 1e-8};
  c.line_den = {1, 1e-4, -2e-4, 1e-5, 1e-6, 0, 0, 1e-6, 2e-6, 0,
                0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  c.samp_num = {-0.002, 1.02, 0.01, -0.03, 2e-4, -1e-5, 1e-5, 3e-5, -1e-5, 2e-6,
                0, 1e-6, 1e-7, 0, 2e-7, 0, 1e-7, 0, 1e-7, 0};
  c.samp_den = {1, -1e-4, 1e-4, 2e-5, 0, 1e-6, 0, 0, 1e-6, 0,
                0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  return c;
}

GDALRPCInfoV2 ToInfo(const RpcCoefficients& c) {
  GDALRPCInfoV2 i{};
  i.dfLINE_OFF = c.line_off; i.dfSAMP_OFF = c.samp_off; i.dfLAT_OFF = c.lat_off;
  i.dfLONG_OFF = c.long_off; i.dfHEIGHT_OFF = c.height_off; i.dfLINE_SCALE = c.line_scale;
  i.dfSAMP_SCALE = c.samp_scale; i.dfLAT_SCALE = c.lat_scale; i.dfLONG_SCALE = c.long_scale;
  i.dfHEIGHT_SCALE = c.height_scale;
  for (int k = 0; k < 20; ++k) {
    i.adfLINE_NUM_COEFF[k] = c.line_num[k]; i.adfLINE_DEN_COEFF[k] = c.line_den[k];
    i.adfSAMP_NUM_COEFF[k] = c.samp_num[k]; i.adfSAMP_DEN_COEFF[k] = c.samp_den[k];
  }
  i.dfMIN_LONG = -180; i.dfMAX_LONG = 180; i.dfMIN_LAT = -90; i.dfMAX_LAT = 90;
  return i;
}

TEST(RpcCamera, MatchesDirectGdalTransformerInUtm) {
  testing::ScratchDir dir;
  const RpcCoefficients rpc = TestRpc();
  // Through the file: written as _RPC.TXT, read back by dimkit's parser.
  const std::string txt = dir.Path("img_RPC.TXT");
  io::WriteRpcTxt(txt, rpc);
  const RpcCoefficients parsed = io::ReadRpcCoefficients(txt);
  RpcCamera cam(12000, 10000, parsed, "EPSG:32631");

  const GDALRPCInfoV2 info = ToInfo(rpc);
  void* gdal = GDALCreateRPCTransformerV2(&info, FALSE, 1e-8, nullptr);
  ASSERT_NE(gdal, nullptr);
  OGRSpatialReference utm, wgs;
  utm.importFromEPSG(32631);
  wgs.importFromEPSG(4979);
  utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> to_wgs(OGRCreateCoordinateTransformation(&utm, &wgs));

  std::mt19937 rng(1);
  std::uniform_real_distribution<double> dlat(-0.04, 0.04), dlon(-0.06, 0.06), h(0, 600);
  OGRCoordinateTransformation* to_utm = OGRCreateCoordinateTransformation(&wgs, &utm);
  for (int i = 0; i < 300; ++i) {
    double x = 1.44 + dlon(rng), y = 43.6 + dlat(rng), z = h(rng);
    ASSERT_TRUE(to_utm->Transform(1, &x, &y, &z));
    const Eigen::Vector3d X(x, y, z);
    Eigen::Vector3d uvh;
    ASSERT_TRUE(cam.Project(X, &uvh));
    double gx = x, gy = y, gz = z;
    ASSERT_TRUE(to_wgs->Transform(1, &gx, &gy, &gz));
    int ok = 0;
    GDALRPCTransform(gdal, TRUE, 1, &gx, &gy, &gz, &ok);
    ASSERT_TRUE(ok);
    EXPECT_NEAR(uvh.x(), gx - 0.5, 1e-9);  // GDAL's corner convention -> dimkit's centre
    EXPECT_NEAR(uvh.y(), gy - 0.5, 1e-9);
    EXPECT_NEAR(uvh.z(), z, 1e-9);         // ellipsoidal height (UTM/WGS84 has no vertical shift)
    const Eigen::Vector3d back = cam.Unproject(uvh.x(), uvh.y(), uvh.z());
    EXPECT_LT((back - X).head<2>().norm(), 1e-4);  // metres; GDAL's inverse iterates to 1e-6 px
  }
  delete to_utm;
  GDALDestroyRPCTransformer(gdal);
}

TEST(RpcCamera, OurTxtWriterIsWhatGdalReadsBesideAnImage) {
  // GDAL picks up IMG_RPC.TXT beside IMG.tif: the coefficients it sees must be ours.
  testing::ScratchDir dir;
  const RpcCoefficients rpc = TestRpc();
  io::WriteImage8(dir.Path("img.tif"), Image8(8, 8, 1));
  io::WriteRpcTxt(dir.Path("img_RPC.TXT"), rpc);
  const RpcCoefficients via_gdal = io::ReadRpcCoefficients(dir.Path("img.tif"));
  EXPECT_DOUBLE_EQ(via_gdal.line_off, rpc.line_off);
  EXPECT_DOUBLE_EQ(via_gdal.height_scale, rpc.height_scale);
  for (int k = 0; k < 20; ++k) {
    EXPECT_DOUBLE_EQ(via_gdal.line_num[k], rpc.line_num[k]);
    EXPECT_DOUBLE_EQ(via_gdal.samp_den[k], rpc.samp_den[k]);
  }
}

TEST(RpcCamera, CorrectionIsAppliedAndInverted) {
  const std::array<double, 6> corr = {1.5, 1e-4, -2e-4, -0.75, 3e-5, 1e-4};
  RpcCamera plain(12000, 10000, TestRpc(), "EPSG:4979");
  RpcCamera corrected(12000, 10000, TestRpc(), "EPSG:4979", corr);
  const Eigen::Vector3d X(1.45, 43.61, 250);  // lon, lat, h: the world is WGS84 itself here
  Eigen::Vector3d a, b;
  ASSERT_TRUE(plain.Project(X, &a));
  ASSERT_TRUE(corrected.Project(X, &b));
  EXPECT_NEAR(b.x(), a.x() + corr[0] + corr[1] * a.x() + corr[2] * a.y(), 1e-9);
  EXPECT_NEAR(b.y(), a.y() + corr[3] + corr[4] * a.x() + corr[5] * a.y(), 1e-9);
  const Eigen::Vector3d back = corrected.Unproject(b.x(), b.y(), b.z());
  EXPECT_NEAR(back.x(), X.x(), 1e-9);
  EXPECT_NEAR(back.y(), X.y(), 1e-9);
}

TEST(RpcCamera, RefusesLocalFrameAndUnknownCrs) {
  EXPECT_INPUT_ERROR(RpcCamera(10, 10, TestRpc(), ""), "crs");
  EXPECT_INPUT_ERROR(RpcCamera(10, 10, TestRpc(), "EPSG:999999"), "EPSG:999999");
}

TEST(RpcCamera, RpbFileGivesTheSameCoefficients) {
  testing::ScratchDir dir;
  const RpcCoefficients rpc = TestRpc();
  std::ofstream f(dir.Path("img.RPB"));
  f.precision(17);
  f << "satId = \"TEST\";\nbandId = \"P\";\nSpecId = \"RPC00B\";\nBEGIN_GROUP = IMAGE\n"
    << "\terrBias = 1.0;\n\terrRand = 0.1;\n"
    << "\tlineOffset = " << rpc.line_off << ";\n\tsampOffset = " << rpc.samp_off << ";\n"
    << "\tlatOffset = " << rpc.lat_off << ";\n\tlongOffset = " << rpc.long_off << ";\n"
    << "\theightOffset = " << rpc.height_off << ";\n\tlineScale = " << rpc.line_scale << ";\n"
    << "\tsampScale = " << rpc.samp_scale << ";\n\tlatScale = " << rpc.lat_scale << ";\n"
    << "\tlongScale = " << rpc.long_scale << ";\n\theightScale = " << rpc.height_scale << ";\n";
  auto list = [&](const char* name, const std::array<double, 20>& v) {
    f << "\t" << name << " = (\n";
    for (int k = 0; k < 20; ++k) f << "\t\t\t" << v[k] << (k < 19 ? ",\n" : ");\n");
  };
  list("lineNumCoef", rpc.line_num); list("lineDenCoef", rpc.line_den);
  list("sampNumCoef", rpc.samp_num); list("sampDenCoef", rpc.samp_den);
  f << "END_GROUP = IMAGE\nEND;\n";
  f.close();
  const RpcCoefficients parsed = io::ReadRpcCoefficients(dir.Path("img.RPB"));
  EXPECT_DOUBLE_EQ(parsed.samp_off, rpc.samp_off);
  for (int k = 0; k < 20; ++k) EXPECT_DOUBLE_EQ(parsed.line_den[k], rpc.line_den[k]);
}

}  // namespace
}  // namespace dimkit
