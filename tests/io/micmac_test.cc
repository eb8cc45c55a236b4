// MicMac import against Ori- folders written by tests/io/orientation_writers.h: radial and
// Fraser distortions centred on the principal point convert exactly (1e-6 px); a distortion
// centre elsewhere is fitted, the residual reported is the one measured, and refused above the
// limit; what cannot be read is refused by name.
#include "io/micmac.h"

#include <fstream>

#include <gtest/gtest.h>

#include "tests/io/orientation_writers.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {
using testing::MaxProjectionGap;
using testing::NamedCameras;

NamedCameras Cameras() {
  Distortion d;
  d.k1 = -0.07, d.k2 = 0.025, d.p1 = 0.0009, d.p2 = -0.0011;
  NamedCameras cams;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.4 * i, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(M_PI - 0.04 * i, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix()
                                  .transpose();
    cams.emplace_back("IMG_" + std::to_string(i), PinholeCamera(800, 600, 1100 + 5 * i, 1100 + 5 * i, 402.5 - i,
                                                                297.25 + i, d, r, Eigen::Vector3d(10 * i, -5 * i, 250)));
  }
  return cams;
}

Distortion RadialOnly(Distortion d) {
  d.p1 = d.p2 = 0;
  return d;
}

TEST(Micmac, RadialAndFraserConvertExactly) {
  testing::ScratchDir dir;
  NamedCameras radial;
  for (const auto& [id, c] : Cameras())
    radial.emplace_back(id, PinholeCamera(c.Width(), c.Height(), c.fx(), c.fy(), c.cx(), c.cy(),
                                          RadialOnly(c.distortion()), c.rotation(), c.center()));
  testing::WriteMicmacOrientation(dir.Path("p1"), "Rad", radial);
  const NamedCameras fraser = Cameras();
  testing::MicmacLens lens;
  lens.kind = "ModPhgrStd";
  testing::WriteMicmacOrientation(dir.Path("p2"), "Fraser", fraser, lens);
  for (const auto& [ori, cams] : {std::pair{dir.Path("p1/Ori-Rad"), radial}, {dir.Path("p2/Ori-Fraser"), fraser}}) {
    const std::vector<MicmacOrientation> o = ReadMicmacOrientations(ori);
    ASSERT_EQ(o.size(), 3u);
    for (size_t i = 0; i < o.size(); ++i) {
      EXPECT_EQ(o[i].image, cams[i].first + ".tif");
      // MicMac's own model against the original camera, then the converted one.
      EXPECT_LT(MaxProjectionGap(cams[i].second, MicmacToPinhole(o[i], {}, 0.1).camera), 1e-6) << ori;
      EXPECT_TRUE(MicmacToPinhole(o[i], {}, 0.1).exact);
    }
  }
}

TEST(Micmac, OffCentreDistortionIsFittedAndItsResidualReported) {
  testing::ScratchDir dir;
  const NamedCameras cams = Cameras();
  testing::MicmacLens lens;
  lens.kind = "ModPhgrStd";
  lens.centre_offset = {6, -4};
  lens.b1 = 2e-5;
  testing::WriteMicmacOrientation(dir.Path("p"), "Fit", cams, lens);
  const std::vector<MicmacOrientation> o = ReadMicmacOrientations(dir.Path("p/Ori-Fit"));
  const MicmacConversion c = MicmacToPinhole(o[0], {}, 0.5);
  EXPECT_FALSE(c.exact);
  EXPECT_GT(c.max_residual_px, 1e-5);
  EXPECT_LT(c.max_residual_px, 0.5);
  // The residual is MicMac's model against the fitted camera, measured independently here.
  double worst = 0;
  for (int j = 0; j <= 20; ++j)
    for (int i = 0; i <= 20; ++i) {
      const Eigen::Vector3d x = c.camera.Unproject(799.0 * i / 20, 599.0 * j / 20, 100);
      Eigen::Vector3d uvd;
      ASSERT_TRUE(c.camera.Project(x, &uvd));
      const Eigen::Vector3d xc = o[0].cam_to_world.transpose() * (x - o[0].centre);
      worst = std::max(worst, (o[0].Project(xc.x() / xc.z(), xc.y() / xc.z()) - uvd.head<2>()).norm());
    }
  EXPECT_LT(worst, 1.5 * c.max_residual_px + 1e-6);
  EXPECT_GT(worst, 0.3 * c.max_residual_px);
  EXPECT_INPUT_ERROR(MicmacToPinhole(o[0], {}, 1e-9), "Orientation-IMG_0.tif.xml", "--max-fit-residual");
}

TEST(Micmac, UnreadableOrientationsAreRefusedByName) {
  testing::ScratchDir dir;
  testing::WriteMicmacOrientation(dir.Path("p"), "A", Cameras());
  const std::string ori = dir.Path("p/Ori-A/Orientation-IMG_1.tif.xml");
  std::ifstream in(ori);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto rewrite = [&](const std::string& from, const std::string& to, const std::string& from2 = "",
                     const std::string& to2 = "") {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    if (!from2.empty()) s.replace(s.find(from2), from2.size(), to2);
    std::ofstream(ori) << s;
  };
  rewrite("<CodageMatr>", "<CodageAngulaire>1 2 3</CodageAngulaire><X>", "</CodageMatr>", "</X>");
  EXPECT_INPUT_ERROR(ReadMicmacOrientations(dir.Path("p/Ori-A")), "IMG_1", "CodageAngulaire", "not supported");
  rewrite("eProjStenope", "eProjOrthographique");
  EXPECT_INPUT_ERROR(ReadMicmacOrientations(dir.Path("p/Ori-A")), "eProjOrthographique", "not supported");
  rewrite("<Centre>", "<Centre>1 ");
  EXPECT_INPUT_ERROR(ReadMicmacOrientations(dir.Path("p/Ori-A")), "field 'Centre'", "3 number");
  rewrite("Ori-A/AutoCal-IMG_1.xml", "Ori-A/missing.xml");
  EXPECT_INPUT_ERROR(ReadMicmacOrientations(dir.Path("p/Ori-A")), "missing.xml", "not found");
  std::ofstream(ori) << good;
  std::ofstream(dir.Path("p/Ori-A/AutoCal-IMG_2.xml"))
      << "<ExportAPERO><CalibrationInternConique><KnownConv>eConvApero_DistM2C</KnownConv><PP>400 300</PP>"
         "<F>1000</F><SzIm>800 600</SzIm><CalibDistortion><ModUnif><TypeModele>eModeleEbner</TypeModele>"
         "</ModUnif></CalibDistortion></CalibrationInternConique></ExportAPERO>";
  EXPECT_INPUT_ERROR(ReadMicmacOrientations(dir.Path("p/Ori-A")), "AutoCal-IMG_2.xml", "ModUnif (eModeleEbner)");
  std::ofstream(dir.Path("p/Ori-A/AutoCal-IMG_2.xml")) << "<ExportAPERO><Calib";
  EXPECT_INPUT_ERROR(ReadMicmacOrientations(dir.Path("p/Ori-A")), "AutoCal-IMG_2.xml", "not readable XML");
}

}  // namespace
}  // namespace dimkit::io
