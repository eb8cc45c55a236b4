// End to end on exact scenes: a textured plane at a known depth (pinhole with distortion) or
// height (RPC) seen by three views is recovered to < 0.1 GSD; envelopes follow the coarse result.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "matching/pyramid.h"
#include "sim/pushbroom.h"
#include "sim/plane_scene.h"

namespace dimkit::matching {
namespace {

double MedianAbsError(const RasterF& value, double truth, int border, double* valid_share) {
  std::vector<double> e;
  int64_t n = 0;
  for (int y = border; y < value.Height() - border; ++y)
    for (int x = border; x < value.Width() - border; ++x) {
      ++n;
      if (IsValid(value.At(x, y))) e.push_back(std::fabs(value.At(x, y) - truth));
    }
  *valid_share = double(e.size()) / n;
  if (e.empty()) return INFINITY;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

TEST(MatchMultiView, DistortedPinholePlaneWithinATenthOfTheGsd) {
  // 100 m above the plane, f = 400 px: GSD 0.25 m, a 60 m x 40 m footprint; B/H 0.35 on either
  // side (each query sees 42 % of the reference).
  const double gsd = 0.25;
  const PinholeCamera ref = sim::NadirPinhole(240, 160, 400, 0, 100, -0.08);
  const PinholeCamera left = sim::NadirPinhole(240, 160, 400, -35, 100, -0.08);
  const PinholeCamera right = sim::NadirPinhole(240, 160, 400, 35, 100, -0.08);
  const RasterF ir = sim::RenderPinholePlane(ref, 0.35), il = sim::RenderPinholePlane(left, 0.35),
                iq = sim::RenderPinholePlane(right, 0.35);
  MatchOptions o;
  o.hypotheses.step_px = 0.5;  // sub-pixel precision on a plane needs finer steps than 1 px
  const MatchResult r = MatchMultiView({&ir, &ref}, {{&il, &left}, {&iq, &right}}, 80, 125, o);
  ASSERT_EQ(r.levels.size(), 2u);  // 240 x 160: R/2 is the coarsest with a short side >= 48
  double valid = 0;
  const double err = MedianAbsError(r.value, 100.0, 8, &valid);
  EXPECT_GT(valid, 0.97);
  EXPECT_LT(err, 0.1 * gsd) << "median |depth - 100 m|";
  // The finest level searched an envelope, not the full range.
  EXPECT_LT(r.levels.back().mean_envelope, 0.5 * r.levels.back().hypotheses);
}

TEST(MatchMultiView, RpcPlaneWithinATenthOfTheGsd) {
  const double gsd = 0.5, plane = 150;
  const Eigen::Vector3d origin(360000, 4830000, 0);
  std::vector<sim::PushbroomSensor> s;
  std::vector<std::unique_ptr<RpcCamera>> cams;
  std::vector<RasterF> imgs;
  for (double pitch : {0.0, -0.25, 0.25}) {
    s.push_back(sim::MakePushbroom(160, 128, gsd, 600000, plane, {0, 0}, pitch));
    double res = 0;
    cams.push_back(std::make_unique<RpcCamera>(
        160, 128, sim::FitRpc(s.back(), origin, "EPSG:32631", 120, 180, &res), "EPSG:32631"));
    const sim::PushbroomSensor& sensor = s.back();
    imgs.push_back(sim::RenderPlane(160, 128, plane, 0.75, [&](double u, double v, Eigen::Vector3d* o, Eigen::Vector3d* d) {
      sensor.Ray(u, v, o, d);
    }));
  }
  MatchOptions o;
  o.pyramid.levels = 1;
  const MatchResult r = MatchMultiView({&imgs[0], cams[0].get()},
                                       {{&imgs[1], cams[1].get()}, {&imgs[2], cams[2].get()}},
                                       130, 170, o);
  EXPECT_EQ(r.hypotheses.kind, Hypotheses::Kind::kHeight);
  double valid = 0;
  const double err = MedianAbsError(r.value, plane, 8, &valid);
  EXPECT_GT(valid, 0.97);
  EXPECT_LT(err, 0.1 * gsd) << "median |height - 150 m|";
}

TEST(Envelope, FollowsTheCoarseResultWithItsDilations) {
  Hypotheses fine;
  fine.kind = Hypotheses::Kind::kDisparity;
  fine.first = 0;
  fine.step = 1;
  fine.count = 64;
  RasterF coarse(10, 8, 20.f);
  coarse.At(5, 4) = 30.f;
  coarse.At(0, 0) = kInvalidDepth;
  PyramidOptions o;  // a = 7, p = 3
  const Envelope e = EnvelopeFromCoarse(coarse, fine, 20, 16, o);
  // Fine (10, 8) sits in coarse (5, 4): [20 - 7, 30 + 7].
  EXPECT_EQ(e.begin.At(10, 8), 13);
  EXPECT_EQ(e.count.At(10, 8), 37 - 13 + 1);
  // Far from the bump (more than p coarse pixels): [13, 27]; the hole takes its neighbours'.
  EXPECT_EQ(e.begin.At(19, 15), 13);
  EXPECT_EQ(e.count.At(19, 15), 15);
  EXPECT_EQ(e.begin.At(0, 0), 13);
  EXPECT_EQ(e.count.At(0, 0), 15);
}

}  // namespace
}  // namespace dimkit::matching

namespace dimkit::matching {
namespace {

// NCC over 3 x 3 reported as point-wise, as a learned similarity is.
class PointWiseNcc : public NccSimilarity {
 public:
  using NccSimilarity::NccSimilarity;
  bool PointWise() const override { return true; }
};

// The learned-cost window reaches point-wise similarities only: NCC's results are the same with
// and without it, and a point-wise similarity's change (and, on a textured plane, stay right).
TEST(MatchStereo, LearnedWindowFiltersPointWiseSimilaritiesOnly) {
  const PinholeCamera cam = sim::NadirPinhole(160, 120, 400, 0, 100, 0);
  const RasterF left = sim::RenderPinholePlane(cam, 0.35);
  RasterF right(left.Width(), left.Height(), 0.f);
  for (int y = 0; y < left.Height(); ++y)
    for (int x = 0; x + 6 < left.Width(); ++x) right.At(x, y) = left.At(x + 6, y);  // disparity 6
  MatchOptions plain, windowed;
  plain.learned_filter = {0, 0};
  windowed.learned_filter = {2, 20};
  const MatchResult a = MatchStereo(left, right, 0, 16, plain), b = MatchStereo(left, right, 0, 16, windowed);
  auto count_differing = [](const RasterF& u, const RasterF& v) {
    int64_t n = 0;
    for (size_t i = 0; i < u.Size(); ++i) {
      const float p = u.Data()[i], q = v.Data()[i];
      n += !(p == q || (std::isnan(p) && std::isnan(q)));
    }
    return n;
  };
  EXPECT_EQ(count_differing(a.value, b.value), 0) << "NCC pools its own window: never filtered";
  NccOptions single;  // the smallest NCC window, standing for a point-wise similarity
  single.radius = 1;
  const SimilarityFactory point = [single](int, const LevelImage& r, const LevelImage& q, int) {
    return std::make_unique<PointWiseNcc>(r.pixels, q.pixels, single);
  };
  const MatchResult c = MatchStereo(left, right, 0, 16, plain, point), d = MatchStereo(left, right, 0, 16, windowed, point);
  EXPECT_GT(count_differing(c.value, d.value), 0) << "a point-wise similarity's costs are filtered";
  double valid = 0;
  EXPECT_LT(MedianAbsError(d.value, 6.0, 10, &valid), 0.25);
  EXPECT_GT(valid, 0.8);
}

}  // namespace
}  // namespace dimkit::matching
