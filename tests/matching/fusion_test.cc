// Late fusion: two-view depth through the rectified pair against an exact plane (the reference
// as left and as right image), and the fusion rule on hand-made maps.
#include "matching/fusion.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "sim/plane_scene.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

// Median |depth error| and the share of pixels with a depth.
std::pair<double, double> PlaneError(const DepthMap& d, const PinholeCamera& cam) {
  std::vector<double> err;
  for (int v = 0; v < d.Height(); ++v)
    for (int u = 0; u < d.Width(); ++u) {
      if (!std::isfinite(d.At(u, v))) continue;
      const Eigen::Vector3d X1 = cam.Unproject(u, v, 1.0);
      const double t = cam.center().z() / (cam.center().z() - X1.z());  // plane z = 0 at depth t
      err.push_back(std::fabs(d.At(u, v) - t));
    }
  if (err.empty()) return {1e9, 0};
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  return {err[err.size() / 2], double(err.size()) / (d.Width() * d.Height())};
}

// Looking down, pitched by 10 degrees about the north axis, at (x, 0, z). With the two centres at
// different heights the baseline is tilted, so the plane's disparity runs along the rectified
// rows (a mirrored disparity map would put it the wrong way round). Level centres would make it
// constant: rectification turns both views back to nadir.
PinholeCamera Pitched(double x, double z) {
  Eigen::Matrix3d nadir;
  nadir << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() * nadir;
  OpenCvDistortion d;
  d.k1 = -0.02;
  return PinholeCamera(200, 150, 300, 300, 99.5, 74.5, d, R, Eigen::Vector3d(x, 0, z));
}

TEST(PairwiseDepth, RecoversAPlaneWithTheReferenceOnEitherSide) {
  const PinholeCamera west = Pitched(-7.5, 100), east = Pitched(7.5, 106);
  const RasterF iw = sim::RenderPinholePlane(west, 0.4), ie = sim::RenderPinholePlane(east, 0.4);
  MatchOptions o;
  for (bool west_ref : {true, false}) {
    const View ref = west_ref ? View{&iw, &west} : View{&ie, &east};
    const View q = west_ref ? View{&ie, &east} : View{&iw, &west};
    PairDepthInfo info;
    const DepthMap d = PairwiseDepth(ref, q, 80, 120, o, nullptr, "pair", &info);
    const auto [median, share] = PlaneError(d, static_cast<const PinholeCamera&>(*ref.camera));
    // 45 px of disparity at 100 m: 1 px is 2.2 m; sub-pixel SGM should be well below that
    // (measured 0.23-0.25 m).
    EXPECT_LT(median, 0.4) << (west_ref ? "west" : "east") << " as reference";
    EXPECT_GT(share, 0.3) << "the overlap of the pair (measured 0.35-0.46)";
    EXPECT_LE(info.dmin, 30);
    EXPECT_GE(info.dmax, 45);
    EXPECT_NE(info.mirrored, west_ref) << "one of the two orders needs the mirror";
  }
}

TEST(PairwiseDepth, RefusesWhatItCannotRectify) {
  const PinholeCamera a = sim::NadirPinhole(200, 150, 300, 0, 100, 0);
  const PinholeCamera b = sim::NadirPinhole(100, 150, 300, 5, 100, 0);
  const RasterF ia(200, 150), ib(100, 150);
  EXPECT_INPUT_ERROR(PairwiseDepth({&ia, &a}, {&ib, &b}, 80, 120, MatchOptions(), nullptr, "v0-v1"), "v0-v1",
                     "differ in size");
  EXPECT_INPUT_ERROR(PairwiseDepth({&ia, &a}, {&ia, &a}, 120, 80, MatchOptions(), nullptr, "p"), "depth range");
  // A range reaching near zero needs more disparities than an int holds: named as the pair's
  // depth range, not as a --disparities that fuse never takes (issue #25).
  const PinholeCamera c = sim::NadirPinhole(200, 150, 300, 5, 100, 0);
  try {
    PairwiseDepth({&ia, &a}, {&ia, &c}, 1e-9, 120, MatchOptions(), nullptr, "v0-v2");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("pair v0-v2: depths 1e-09-120 m need disparities"), std::string::npos) << m;
    EXPECT_NE(m.find("narrow --depth-range"), std::string::npos) << m;
    EXPECT_EQ(m.find("--disparities"), std::string::npos) << m;
  }
}

TEST(FuseDepths, MedianOfTheAgreeingDepths) {
  const float nan = kInvalidDepth;
  auto map = [](std::vector<float> v) {
    DepthMap m(int(v.size()), 1);
    std::copy(v.begin(), v.end(), m.Data());
    return m;
  };
  // Pixel 0: 100, 100.5, 130 -> median 100.5; 100 and 100.5 agree (1 %), 130 does not -> 100.25.
  // Pixel 1: 100, 120, nan -> median 110, nothing within 1.1 -> none.
  // Pixel 2: 50 only -> fewer than 2 agree -> none.  Pixel 3: no depth at all.
  const DepthMap a = map({100, 100, 50, nan}), b = map({100.5f, 120, nan, nan}), c = map({130, nan, nan, nan});
  FuseOptions o;
  FuseStats st;
  const DepthMap f = FuseDepths({&a, &b, &c}, o, &st);
  EXPECT_FLOAT_EQ(f.At(0, 0), 100.25f);
  EXPECT_TRUE(std::isnan(f.At(1, 0)));
  EXPECT_TRUE(std::isnan(f.At(2, 0)));
  EXPECT_TRUE(std::isnan(f.At(3, 0)));
  EXPECT_EQ(st.fused, 1);
  EXPECT_EQ(st.disagreed, 2);
  EXPECT_EQ(st.unseen, 1);
  o.min_agree = 1;
  EXPECT_FLOAT_EQ(FuseDepths({&a, &b, &c}, o).At(2, 0), 50.f);
  // One map: min_agree is capped by the number of maps, so its depths pass through.
  EXPECT_FLOAT_EQ(FuseDepths({&a}, FuseOptions()).At(2, 0), 50.f);
  o.tolerance = 0;
  EXPECT_INPUT_ERROR(o.Check(), "--tolerance");
}

}  // namespace
}  // namespace dimkit::matching
