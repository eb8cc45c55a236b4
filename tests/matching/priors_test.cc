// Geometry priors: rectified pairs put corresponding points on one row, maps invert each other,
// homographies align the query with the reference, bad pairs are refused.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "matching/geometry.h"
#include "matching/priors.h"
#include "sim/plane_scene.h"
#include "sim/pushbroom.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

// The aligned position of a native point, bilinear in the map.
Eigen::Vector2d At(const AlignMaps& m, double x, double y) {
  const int ix = int(x), iy = int(y);
  const double fx = x - ix, fy = y - iy;
  auto lerp = [&](const RasterF& r) {
    return (1 - fy) * ((1 - fx) * r.At(ix, iy) + fx * r.At(ix + 1, iy)) +
           fy * ((1 - fx) * r.At(ix, iy + 1) + fx * r.At(ix + 1, iy + 1));
  };
  return {lerp(m.from_x), lerp(m.from_y)};
}

TEST(EpipolarPrior, CorrespondingPointsShareARow) {
  for (double across : {0.0, 25.0}) {  // baseline along rows, then mostly along columns
    const PinholeCamera ref = sim::NadirPinhole(240, 160, 300, 0, 100, -0.08);
    const PinholeCamera q(240, 160, 300, 300, 119.5, 79.5, ref.distortion(), ref.rotation(),
                          Eigen::Vector3d(across > 0 ? 5 : 20, across, 100));
    auto prior = MakeEpipolarPrior(ref, q, Rotate::kAuto, 100, "a-b");
    for (int s : {1, 2}) {
      auto rs = ScaleCamera(ref, s), qs = ScaleCamera(q, s);
      const AlignMaps mr = prior->Maps(s, true, rs->Width(), rs->Height());
      const AlignMaps mq = prior->Maps(s, false, qs->Width(), qs->Height());
      double worst = 0;
      int n = 0;
      for (int y = 5; y < rs->Height() - 5; y += 4)
        for (int x = 5; x < rs->Width() - 5; x += 4) {
          Eigen::Vector3d p;
          if (!qs->Project(rs->Unproject(x, y, 90 + (x % 20)), &p)) continue;
          if (p[0] < 1 || p[1] < 1 || p[0] > qs->Width() - 2 || p[1] > qs->Height() - 2) continue;
          const Eigen::Vector2d a = At(mr, x, y), b = At(mq, p[0], p[1]);
          if (!a.allFinite() || !b.allFinite()) continue;
          worst = std::max(worst, std::fabs(a.y() - b.y()));
          ++n;
        }
      EXPECT_GT(n, 40);
      EXPECT_LT(worst, 0.05) << "baseline across " << across << ", level 1/" << s << ": rows differ";
    }
  }
}

TEST(Priors, MapsInvertEachOther) {
  const PinholeCamera ref = sim::NadirPinhole(200, 150, 300, 0, 100, -0.05);
  const RasterF im = sim::RenderPinholePlane(ref, 2.0, 1);
  for (Rotate r : {Rotate::kNone, Rotate::kQuarter}) {
    auto prior = MakeEpipolarPrior(ref, sim::NadirPinhole(200, 150, 300, 15, 100, -0.05), r, 100, "a-b");
    const AlignMaps m = prior->Maps(1, true, 200, 150);
    if (r == Rotate::kQuarter) {
      EXPECT_EQ(m.to_x.Width(), 150);
    }
    PlanarImage aligned = PlanarImage::FromRaster(ToAligned(im, m));
    const PlanarImage back = FromAligned(aligned, m);
    double sum = 0;
    int n = 0;
    for (int y = 20; y < 130; ++y) {
      for (int x = 20; x < 180; ++x, ++n) sum += std::fabs(back.data[y * 200 + x] - im.At(x, y));
    }
    EXPECT_LT(sum / n, 1.5) << "a round trip through the aligned geometry blurs, it does not move";
  }
}

TEST(HomographyPrior, AlignsTheQueryWithTheReference) {
  // A plane seen by two views: the homography is exact; the aligned query is the reference.
  const PinholeCamera ref = sim::NadirPinhole(240, 180, 300, 0, 100, 0);
  const PinholeCamera q = sim::NadirPinhole(240, 180, 300, 12, 100, 0);
  const RasterF ir = sim::RenderPinholePlane(ref, 0.5, 1), iq = sim::RenderPinholePlane(q, 0.5, 1);
  Image8 r8(240, 180), q8(240, 180);
  for (size_t i = 0; i < ir.Size(); ++i) {
    r8.Data()[i] = uint8_t(std::lround(ir.Data()[i]));
    q8.Data()[i] = uint8_t(std::lround(iq.Data()[i]));
  }
  auto prior = MakeHomographyPrior(r8, ref, q8, q, Rotate::kNone, 100, "a-b");
  const AlignMaps mq = prior->Maps(1, false, 240, 180);
  const RasterF aligned = ToAligned(iq, mq);
  double err = 0;
  int n = 0;
  for (int y = 20; y < 160; ++y)
    for (int x = 60; x < 180; ++x, ++n) err += std::fabs(aligned.At(x, y) - ir.At(x, y));
  EXPECT_LT(err / n, 3.0) << "mean grey difference, aligned query vs reference";
  // Parallax along columns turns the pair.
  const PinholeCamera qv = sim::NadirPinhole(240, 180, 300, 0, 100, 0);
  const PinholeCamera q2(240, 180, 300, 300, 119.5, 89.5, qv.distortion(), qv.rotation(), Eigen::Vector3d(0, 12, 100));
  EXPECT_TRUE(ParallaxAlongColumns(ref, q2, 100));
  EXPECT_FALSE(ParallaxAlongColumns(ref, q, 100));
}

TEST(Priors, BadPairsAreRefused) {
  const PinholeCamera ref = sim::NadirPinhole(120, 90, 300, 0, 100, 0);
  const Eigen::Vector3d origin(360000, 4830000, 0);
  double res = 0;
  const auto s = sim::MakePushbroom(120, 90, 0.5, 600000, 150, {0, 0}, 0.1);
  const RpcCamera rpc(120, 90, sim::FitRpc(s, origin, "EPSG:32631", 100, 200, &res), "EPSG:32631");
  EXPECT_INPUT_ERROR(MakeEpipolarPrior(ref, rpc, Rotate::kAuto, 100, "v00-s01"), "v00-s01", "--prior homography");
  std::mt19937 rng(3);
  Image8 a(120, 90), b(120, 90);
  for (auto* im : {&a, &b})
    for (uint8_t& v : im->Vector()) v = uint8_t(rng() % 256);
  EXPECT_INPUT_ERROR(MakeHomographyPrior(a, ref, b, ref, Rotate::kAuto, 100, "v00-v07"), "v00-v07");
  EXPECT_INPUT_ERROR(ParseRotate("45"), "--rotate");
}

}  // namespace
}  // namespace dimkit::matching
