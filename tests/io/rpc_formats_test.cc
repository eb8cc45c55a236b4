// RPC encodings users have: the GeoTIFF tag, OSSIM .geom keyword lists and DIMAP v2 RPC_*.XML,
// checked on the real Pleiades models of ../shared/data/real/pleiades (CNES shareloc's test
// data) against the projections its README lists, and against each other.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "io/scene_io.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

const std::string kCamera = "PHR1B_P_201709281038393_SEN_PRG_FC_178609-001";

// GDAL's corner-based pixel of (lon, lat, h) through `rpc`, on a WGS84 3-D world.
Eigen::Vector2d CornerPixel(const RpcCoefficients& rpc, double lon, double lat, double h) {
  RpcCamera cam(40000, 22940, rpc, "EPSG:4979");
  Eigen::Vector3d uvh;
  EXPECT_TRUE(cam.Project({lon, lat, h}, &uvh));
  return {uvh.x() + 0.5, uvh.y() + 0.5};
}

TEST(RpcFormats, ExpectedProjectionsOfEveryEncoding) {
  const std::string dir = testing::SharedPath("data/real/pleiades/rpc");
  DIMKIT_SKIP_WITHOUT(dir, "data/real/pleiades/rpc");
  for (const std::string file : {kCamera + ".tif", kCamera + ".geom", "RPC_" + kCamera + ".XML"}) {
    SCOPED_TRACE(file);
    const RpcCoefficients c = ReadRpcCoefficients(dir + "/" + file);
    EXPECT_EQ(c.samp_off, 19999.5);  // DIMAP's 1-based 20000.5, made 0-based
    EXPECT_EQ(c.line_off, 11469.5);
    const Eigen::Vector2d p = CornerPixel(c, 7.048662660737769592, 43.72774839443545858, 0);
    EXPECT_NEAR(p.x(), 100.5, 1e-2);
    EXPECT_NEAR(p.y(), 200.5, 1e-2);
  }
  const RpcCoefficients other = ReadRpcCoefficients(dir + "/PHR1B_P_201709281038045_SEN_PRG_FC_178608-001.geom");
  const Eigen::Vector2d q = CornerPixel(other, 7.11526088296757386, 43.68428117931356525, 850);
  EXPECT_NEAR(q.x(), 10121.5657, 1e-2);
  EXPECT_NEAR(q.y(), 10236.4310, 1e-2);
}

TEST(RpcFormats, EncodingsOfOneCameraAgreeCoefficientByCoefficient) {
  const std::string dir = testing::SharedPath("data/real/pleiades/rpc");
  DIMKIT_SKIP_WITHOUT(dir, "data/real/pleiades/rpc");
  const RpcCoefficients tag = ReadRpcCoefficients(dir + "/" + kCamera + ".tif");
  for (const std::string file : {kCamera + ".geom", "RPC_" + kCamera + ".XML"}) {
    SCOPED_TRACE(file);
    const RpcCoefficients c = ReadRpcCoefficients(dir + "/" + file);
    for (int k = 0; k < 20; ++k) {
      EXPECT_NEAR(c.line_num[k], tag.line_num[k], 1e-12 * (1 + std::abs(tag.line_num[k])));
      EXPECT_NEAR(c.line_den[k], tag.line_den[k], 1e-12 * (1 + std::abs(tag.line_den[k])));
      EXPECT_NEAR(c.samp_num[k], tag.samp_num[k], 1e-12 * (1 + std::abs(tag.samp_num[k])));
      EXPECT_NEAR(c.samp_den[k], tag.samp_den[k], 1e-12 * (1 + std::abs(tag.samp_den[k])));
    }
    EXPECT_NEAR(c.lat_off, tag.lat_off, 1e-12);
    EXPECT_NEAR(c.long_scale, tag.long_scale, 1e-12);
    EXPECT_EQ(c.height_off, tag.height_off);
  }
}

// The Ventoux crop: its full-product .geom plus the crop's origin (read from the crop's pixel-grid
// geotransform) projects as the crop's own GeoTIFF RPC tag does.
TEST(RpcFormats, CropOriginFromTheGeotransform) {
  const std::string root = testing::SharedPath("data/real/pleiades");
  DIMKIT_SKIP_WITHOUT(root, "data/real/pleiades");
  testing::ScratchDir dir;
  for (const std::string side : {"left", "right"}) {
    SCOPED_TRACE(side);
    const int w = side == "left" ? 500 : 498, h = side == "left" ? 500 : 495;
    const std::string geom_cam = dir.Path(side + "_geom.json"), tag_cam = dir.Path(side + "_tag.json");
    WriteTextFile(geom_cam, StrCat(R"({"model": "rpc", "width": )", w, R"(, "height": )", h, R"(, "rpc": ")", root,
                                   "/rectification/", side, R"(_image.geom"})"));
    WriteTextFile(tag_cam, StrCat(R"({"model": "rpc", "width": )", w, R"(, "height": )", h, R"(, "rpc": ")", root,
                                  "/crops_with_rpc/ventoux_", side, R"(_rpc.tif"})"));
    const std::string image = StrCat(root, "/image/phr_ventoux/", side, "_image.tif");
    const auto from_geom = ReadCamera(geom_cam, "EPSG:32631", image);
    const auto from_tag = ReadCamera(tag_cam, "EPSG:32631", StrCat(root, "/crops_with_rpc/ventoux_", side, "_rpc.tif"));
    double worst = 0;
    for (int y = 0; y < h; y += 70)
      for (int x = 0; x < w; x += 70) {
        const Eigen::Vector3d X = from_tag->Unproject(x, y, 600);
        Eigen::Vector3d a, b;
        ASSERT_TRUE(from_geom->Project(X, &a));
        ASSERT_TRUE(from_tag->Project(X, &b));
        worst = std::max(worst, (a - b).head<2>().norm());
      }
    EXPECT_LT(worst, 1e-2);
    // Without the image (no origin known), the .geom is the full product's: 5000-odd px away.
    const auto plain = ReadCamera(geom_cam, "EPSG:32631");
    Eigen::Vector3d p;
    ASSERT_TRUE(plain->Project(from_tag->Unproject(10, 10, 600), &p));
    EXPECT_GT(p.x(), 4000);
  }
}

TEST(RpcFormats, IncompleteFilesNameTheMissingField) {
  testing::ScratchDir dir;
  WriteTextFile(dir.Path("a.geom"), "polynomial_format:  B\nline_off:  5\n");
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("a.geom")), "a.geom", "samp_off", "missing");
  WriteTextFile(dir.Path("b.geom"), "polynomial_format:  A\n");
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("b.geom")), "b.geom", "polynomial_format");
  WriteTextFile(dir.Path("RPC_c.XML"), "<Dimap_Document><Rational_Function_Model><Global_RFM><Inverse_Model>"
                                         "<SAMP_NUM_COEFF_1>1</SAMP_NUM_COEFF_1></Inverse_Model><RFM_Validity>"
                                         "<LINE_OFF>1</LINE_OFF></RFM_Validity></Global_RFM></Rational_Function_Model>"
                                         "</Dimap_Document>");
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("RPC_c.XML")), "RPC_c.XML", "SAMP_OFF", "missing");
  WriteTextFile(dir.Path("RPC_d.XML"), "<Dimap_Document><Other/></Dimap_Document>");
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("RPC_d.XML")), "RPC_d.XML", "Inverse_Model");
  WriteTextFile(dir.Path("RPC_e.XML"), "not xml at all <<<");
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("RPC_e.XML")), "RPC_e.XML");
}

}  // namespace
}  // namespace dimkit::io

namespace dimkit::io {
namespace {

// Corrupt coefficients are refused where they are read, naming the file and the coefficient
// (issue #37: they used to surface later as "overlaps no other image" or "0 SIFT matches").
TEST(RpcFormats, CorruptCoefficientsAreRefusedByName) {
  testing::ScratchDir dir;
  RpcCoefficients good;
  good.line_off = 400, good.samp_off = 400, good.lat_off = 44.1, good.long_off = 5.2, good.height_off = 800;
  good.line_scale = good.samp_scale = 400, good.lat_scale = good.long_scale = 0.05, good.height_scale = 500;
  good.line_num[2] = -1, good.samp_num[1] = 1, good.line_den[0] = good.samp_den[0] = 1;
  WriteRpcTxt(dir.Path("good_RPC.TXT"), good);
  EXPECT_NO_THROW(ReadRpcCoefficients(dir.Path("good_RPC.TXT")));
  RpcCoefficients c = good;
  c.line_scale = 0;
  WriteRpcTxt(dir.Path("scale_RPC.TXT"), c);
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("scale_RPC.TXT")), "scale_RPC.TXT", "LINE_SCALE is 0");
  c = good;
  c.samp_den.fill(0);
  WriteRpcTxt(dir.Path("den_RPC.TXT"), c);
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("den_RPC.TXT")), "den_RPC.TXT", "SAMP_DEN_COEFF_1..20 are all 0");
  c = good;
  c.line_num[6] = NAN;
  WriteRpcTxt(dir.Path("nan_RPC.TXT"), c);
  EXPECT_INPUT_ERROR(ReadRpcCoefficients(dir.Path("nan_RPC.TXT")), "nan_RPC.TXT", "LINE_NUM_COEFF_7");
  EXPECT_EQ(RpcProblem(good), "");
}

}  // namespace
}  // namespace dimkit::io
