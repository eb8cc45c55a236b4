// Training pairs: disparities against closed-form plane geometry, photometric agreement of
// left (u, v) and right (u - d, v) on rendered synthetic images, occlusion masks against the
// synthetic scene's ray-cast visibility, and the depth resampling rules.
#include "gt/training_pairs.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/rectification.h"
#include "io/scene_io.h"
#include "sim/plane_scene.h"
#include "sim/synthetic_scene.h"
#include "tests/test_util.h"

namespace dimkit::gt {
namespace {

// A pinhole at (x, 0, height) looking down, rolled and pitched a little, with distortion.
PinholeCamera TiltedCamera(double x, double roll_deg, double pitch_deg) {
  Eigen::Matrix3d nadir;
  nadir << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(pitch_deg * M_PI / 180, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix() * nadir;
  OpenCvDistortion d;
  d.k1 = -0.05;
  d.p1 = 0.001;
  return PinholeCamera(240, 180, 400, 402, 121, 88, d, R, Eigen::Vector3d(x, 0.5 * x, 100));
}

// Exact z-depth of the plane z = 0 at each native pixel.
DepthMap PlaneDepth(const PinholeCamera& c) {
  DepthMap d(c.Width(), c.Height());
  for (int v = 0; v < c.Height(); ++v)
    for (int u = 0; u < c.Width(); ++u) {
      const Eigen::Vector3d X1 = c.Unproject(u, v, 1.0);
      const double t = c.center().z() / (c.center().z() - X1.z());  // X = C + t (X1 - C) on z = 0
      d.At(u, v) = float(t);
    }
  return d;
}

Image8 ToImage8(const RasterF& r) {
  Image8 out(r.Width(), r.Height());
  for (size_t i = 0; i < r.Size(); ++i) out.Data()[i] = uint8_t(std::clamp(r.Data()[i], 0.f, 255.f));
  return out;
}

TEST(TrainingPair, DisparityIsFocalTimesBaselineOverRectifiedDepth) {
  const PinholeCamera west = TiltedCamera(-12, 1.0, -0.5), east = TiltedCamera(12, -0.7, 0.8);
  const DepthMap dw = PlaneDepth(west), de = PlaneDepth(east);
  const Image8 iw = ToImage8(sim::RenderPinholePlane(west, 0.6, 1)), ie = ToImage8(sim::RenderPinholePlane(east, 0.6, 1));
  PairExportOptions o;
  // Given east first: the export must make west (larger aligned columns) the left image.
  const TrainingPair p = MakeTrainingPair({"east", &east, &ie, &de}, {"west", &west, &iw, &dw}, o);
  EXPECT_EQ(p.left_id, "west");
  EXPECT_EQ(p.right_id, "east");
  // Closed form: the rectified ray of each left pixel meets the plane at rectified depth z.
  const RectifiedPair rect(west, east, o.alpha);
  ASSERT_FALSE(rect.Turned());
  const Eigen::Matrix3d Kinv = rect.K().inverse();
  const double fb = double(p.meta["focal"]) * double(p.meta["baseline"]);
  EXPECT_NEAR(p.meta["baseline"].get<double>(), (west.center() - east.center()).norm(), 1e-9);
  std::vector<double> err;
  int known = 0;
  for (int y = 0; y < p.disparity.Height(); ++y)
    for (int x = 0; x < p.disparity.Width(); ++x) {
      const float d = p.disparity.At(x, y);
      if (!std::isfinite(d)) continue;
      ++known;
      const Eigen::Vector3d ray = rect.Rotation().transpose() * (Kinv * Eigen::Vector3d(x, y, 1));
      const double t = -west.center().z() / ray.z();
      const double z = (rect.Rotation() * (t * ray)).z();
      err.push_back(std::fabs(d - fb / z));
    }
  // The plane fills every native pixel, so every rectified pixel inside the native image has a
  // disparity. (alpha 1 keeps every native pixel: the baseline's 27 degrees to the image rows
  // leave black corners.)
  int inside = 0;
  for (size_t i = 0; i < p.left_valid.Size(); ++i) inside += p.left_valid.Data()[i] != 0;
  EXPECT_GE(known, inside * 0.995);
  ASSERT_GT(known, p.disparity.Width() * p.disparity.Height() / 3);
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.01);
  EXPECT_LT(err[size_t(err.size() * 0.99)], 0.05);
  // A plane hides nothing: every left pixel is visible or outside the right image.
  for (size_t i = 0; i < p.occlusion.Size(); ++i) EXPECT_NE(p.occlusion.Data()[i], kHidden);
}

// Patch NCC of left (u, v) and right (u - d, v), bilinear in the right image.
double PatchNcc(const TrainingPair& p, int u, int v, double d, int r) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int n = 0;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const int x = u + dx, y = v + dy;
      const double xr = x - d;
      const int x0 = int(std::floor(xr));
      if (x < 0 || y < 0 || x >= p.left.Width() || y >= p.left.Height() || x0 < 0 || x0 + 1 >= p.right.Width())
        return NAN;
      const double f = xr - x0;
      const double a = p.left.At(x, y), b = (1 - f) * p.right.At(x0, y) + f * p.right.At(x0 + 1, y);
      sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b;
      ++n;
    }
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
  return va > 1e-6 && vb > 1e-6 ? (sab - sa * sb / n) / std::sqrt(va * vb) : NAN;
}

const sim::SyntheticScene& Tiny() {
  static const sim::SyntheticScene scene = sim::GenerateSyntheticScene(sim::SynthOptionsFromJson(
      io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"), "tiny.json"));
  return scene;
}

std::vector<PairView> TinyViews() {
  std::vector<PairView> views;
  for (const auto& v : Tiny().views) views.push_back({v.id, v.true_camera.get(), &v.image, &v.depth});
  return views;
}

TEST(TrainingPair, LeftAndRightAgreePhotometricallyAtTheDisparity) {
  const std::vector<PairView> views = TinyViews();
  PairExportOptions o;
  const auto pairs = ChoosePairs(views, o);
  ASSERT_TRUE(!pairs.empty() && pairs.front().chosen);
  int checked_pairs = 0;
  for (const PairCandidate& c : pairs) {
    if (!c.chosen) continue;
    const TrainingPair p = MakeTrainingPair(views[c.first], views[c.second], o);
    std::vector<double> at, off;
    double sub[3] = {0, 0, 0};  // mean NCC at d - 0.5, d, d + 0.5
    int nsub[3] = {0, 0, 0};
    for (int v = 4; v < p.left.Height() - 4; v += 2)
      for (int u = 4; u < p.left.Width() - 4; u += 2) {
        const float d = p.disparity.At(u, v);
        if (!std::isfinite(d) || p.occlusion.At(u, v) != kVisible) continue;
        const double s = PatchNcc(p, u, v, d, 3), s_off = PatchNcc(p, u, v, d + 3, 3);
        for (int k = 0; k < 3; ++k) {
          const double q = PatchNcc(p, u, v, d + (k - 1) * 0.5, 3);
          if (std::isfinite(q)) sub[k] += q, ++nsub[k];
        }
        if (std::isfinite(s) && std::isfinite(s_off)) {
          at.push_back(s);
          off.push_back(s_off);
        }
      }
    ASSERT_GT(at.size(), 500u) << p.left_id << "-" << p.right_id;
    std::nth_element(at.begin(), at.begin() + at.size() / 2, at.end());
    std::nth_element(off.begin(), off.begin() + off.size() / 2, off.end());
    // Sensor noise, patches straddling depth edges and textureless roofs pull some down
    // (measured medians 0.85-0.89 on the ten pairs).
    EXPECT_GT(at[at.size() / 2], 0.8) << p.left_id << "-" << p.right_id;
    EXPECT_LT(off[off.size() / 2], 0.6) << "3 px off must not agree as well";
    // The disparity is right to a fraction of a pixel: half a pixel either way agrees less.
    EXPECT_GT(sub[1] / nsub[1], sub[0] / nsub[0] + 0.03) << p.left_id << "-" << p.right_id;
    EXPECT_GT(sub[1] / nsub[1], sub[2] / nsub[2] + 0.03) << p.left_id << "-" << p.right_id;
    ++checked_pairs;
  }
  EXPECT_GE(checked_pairs, 3);
}

TEST(TrainingPair, OcclusionMaskAgreesWithRayCastVisibility) {
  // Tall buildings and a wider base, so that roofs hide much of the streets.
  sim::SynthOptions tall = sim::SynthOptionsFromJson(
      io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"), "tiny.json");
  tall.city.min_height_m = 15;
  tall.city.max_height_m = 35;
  tall.city.buildings = 10;
  tall.cameras.base_to_height = 0.2;
  const sim::SyntheticScene scene = sim::GenerateSyntheticScene(tall);
  std::vector<PairView> views;
  for (const auto& v : scene.views) views.push_back({v.id, v.true_camera.get(), &v.image, &v.depth});
  PairExportOptions o;
  int64_t flagged = 0, flagged_right = 0, hidden = 0, hidden_found = 0;
  for (const sim::SyntheticOcclusion& occ : scene.occlusions) {
    const TrainingPair p = MakeTrainingPair(views[occ.from], views[occ.to], o);
    if (p.left_id != views[occ.from].id) continue;  // the mask is from -> to: left -> right only
    const auto* left = static_cast<const PinholeCamera*>(views[occ.from].camera);
    const auto* right = static_cast<const PinholeCamera*>(views[occ.to].camera);
    const AlignMaps m = RectifiedPair(*left, *right, o.alpha).Maps(0);
    for (int y = 0; y < p.disparity.Height(); ++y)
      for (int x = 0; x < p.disparity.Width(); ++x) {
        if (!std::isfinite(p.disparity.At(x, y))) continue;
        const int u = int(std::lround(m.to_x.At(x, y))), v = int(std::lround(m.to_y.At(x, y)));
        if (!occ.hidden.Contains(u, v)) continue;
        // The ray cast's "not seen" holds both hidden and outside: compare where the surface
        // lands inside the right image.
        if (p.occlusion.At(x, y) == kOutside) continue;
        const bool truth = occ.hidden.At(u, v) != 0, ours = p.occlusion.At(x, y) == kHidden;
        flagged += ours;
        flagged_right += ours && truth;
        hidden += truth;
        hidden_found += truth && ours;
      }
  }
  ASSERT_GT(hidden, 1000);
  const double precision = double(flagged_right) / flagged, recall = double(hidden_found) / hidden;
  // Exact visibility vs depth maps compared at pixel resolution: they differ along edges.
  // Measured: precision 0.99, recall 0.80 (1419 hidden pixels).
  EXPECT_GT(precision, 0.9) << flagged << " flagged";
  EXPECT_GT(recall, 0.7) << hidden << " hidden";
}

TEST(ResampleDepth, NeverMixesDepthsAcrossAnEdgeOrAHole) {
  DepthMap d(4, 2, 10.f);
  d.At(2, 0) = d.At(3, 0) = d.At(2, 1) = d.At(3, 1) = 20.f;
  PairExportOptions o;
  EXPECT_FLOAT_EQ(ResampleDepth(d, 0.5, 0.5, o), 10.f);   // flat: bilinear
  EXPECT_FLOAT_EQ(ResampleDepth(d, 1.4, 0.5, o), 10.f);   // edge between columns 1 and 2: nearest
  EXPECT_FLOAT_EQ(ResampleDepth(d, 1.6, 0.5, o), 20.f);
  d.At(1, 1) = 10.5f;                                       // 5 % apart: beyond the 1 % default
  EXPECT_FLOAT_EQ(ResampleDepth(d, 0.4, 0.4, o), 10.f);   // nearest, (0, 0)
  o.discontinuity = 0.1;
  EXPECT_NEAR(ResampleDepth(d, 0.5, 0.5, o), 10.125f, 1e-5);
  d.At(0, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FLOAT_EQ(ResampleDepth(d, 0.4, 0.4, o), 10.f);   // an unknown neighbour: nearest
  EXPECT_TRUE(std::isnan(ResampleDepth(d, 0.2, 0.8, o)));  // the nearest is unknown
  o.resample = DepthResample::kNearest;
  EXPECT_FLOAT_EQ(ResampleDepth(d, 0.6, 0.2, o), 10.f);
  EXPECT_TRUE(std::isnan(ResampleDepth(d, -0.6, 0.2, o)));
}

TEST(MakeTiles, CoverTheImageWithTheOverlapAskedFor) {
  for (const auto& [w, h] : {std::pair{2500, 1700}, std::pair{1024, 1024}, std::pair{700, 3000}}) {
    const auto tiles = MakeTiles(w, h, 1024, 128);
    std::vector<int> cover(size_t(w) * h, 0);
    for (const TileBox& t : tiles) {
      EXPECT_EQ(t.w, std::min(w, 1024));
      EXPECT_EQ(t.h, std::min(h, 1024));
      ASSERT_TRUE(t.x >= 0 && t.y >= 0 && t.x + t.w <= w && t.y + t.h <= h);
      for (int y = t.y; y < t.y + t.h; ++y)
        for (int x = t.x; x < t.x + t.w; ++x) ++cover[size_t(y) * w + x];
    }
    EXPECT_EQ(*std::min_element(cover.begin(), cover.end()), 1) << w << "x" << h;
    // Neighbours along a row share at least the overlap.
    for (size_t i = 1; i < tiles.size(); ++i)
      if (tiles[i].y == tiles[i - 1].y) EXPECT_GE(tiles[i - 1].x + tiles[i - 1].w - tiles[i].x, 128);
  }
  EXPECT_EQ(MakeTiles(2500, 1700, 1024, 128).size(), 6u);
}

TEST(ChoosePairs, SaysWhyAPairIsLeftOut) {
  std::vector<PairView> views = TinyViews();
  PairExportOptions o;
  o.max_pairs = 2;
  o.min_base_to_height = 0.12;
  const auto pairs = ChoosePairs(views, o);
  int chosen = 0;
  bool beyond = false, bh = false;
  for (const PairCandidate& c : pairs) {
    chosen += c.chosen;
    if (c.chosen) EXPECT_GE(c.base_to_height, 0.12);
    beyond |= c.reason.find("--max-pairs") != std::string::npos;
    bh |= c.reason.find("B/H") != std::string::npos;
  }
  EXPECT_EQ(chosen, 2);
  EXPECT_TRUE(beyond && bh);
  PairExportOptions bad;
  bad.tile_overlap = bad.tile;
  EXPECT_INPUT_ERROR(bad.Check(), "--tile-overlap");
}

}  // namespace
}  // namespace dimkit::gt
