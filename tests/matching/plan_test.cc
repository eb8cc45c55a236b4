// The plan of a match: where the range comes from, which queries are chosen and why, tiles
// aligned to the pyramid.
#include <gtest/gtest.h>

#include "matching/plan.h"
#include "sim/plane_scene.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {

// Nadir views 100 m above the plane z = 0, at these x positions; a Lidar of the plane when asked.
class PlaneScene : public SceneData {
 public:
  PlaneScene(const std::vector<double>& xs, bool lidar) {
    for (size_t i = 0; i < xs.size(); ++i) {
      auto cam = std::make_shared<PinholeCamera>(sim::NadirPinhole(240, 180, 400, xs[i], 100, 0));
      images_.push_back(ToImage8(sim::RenderPinholePlane(*cam, 0.5)));
      cams_.push_back(cam);
      scene_.images.push_back({StrCat("v", i), "", ""});
    }
    scene_.source_path = "plane.json";
    if (lidar) {
      // The plane, with one 12 m roof and two outliers far above and below (noise class 7 and
      // not): the range follows the robust box, not the outliers.
      for (int y = -40; y <= 40; ++y)
        for (int x = -60; x <= 60; ++x) cloud_.PushBack(x, y, (std::abs(x) < 5 && std::abs(y) < 5) ? 12.0 : 0.0);
      cloud_.PushBack(0, 0, 90);
      cloud_.PushBack(1, 1, -80);
    }
  }
  const Scene& scene() const { return scene_; }
  const std::vector<std::shared_ptr<const Camera>>& cams() const { return cams_; }
  Image8 Grey8(int i) const override { return images_[size_t(i)]; }
  std::unique_ptr<PointStream> Lidar() const override {
    return cloud_.Size() ? std::make_unique<MemoryPointStream>(&cloud_) : nullptr;
  }

 private:
  static Image8 ToImage8(const RasterF& r) {
    Image8 out(r.Width(), r.Height());
    for (size_t i = 0; i < r.Size(); ++i)
      out.Data()[i] = uint8_t(std::clamp(std::lround(r.Data()[i]), 0l, 255l));
    return out;
  }
  Scene scene_;
  std::vector<std::shared_ptr<const Camera>> cams_;
  std::vector<Image8> images_;
  PointCloud cloud_;
};

const MatchOptions kSweep;

TEST(PlanMatch, RangeFromTheFlagThenTheLidarThenSift) {
  MatchPlanOptions o;
  o.range = std::make_pair(80.0, 120.0);
  const PlaneScene with_lidar({0, 10, -10}, /*lidar=*/true);
  MatchPlan p = PlanMatch(with_lidar.scene(), with_lidar.cams(), "v0", o, false, &kSweep, with_lidar);
  EXPECT_EQ(p.range.source, "--depth-range");
  EXPECT_DOUBLE_EQ(p.range.min, 80);
  EXPECT_NEAR(p.range.mid, 2.0 / (1 / 80.0 + 1 / 120.0), 1e-9);

  // The Lidar: the roof (depth 88 m) and the ground (100 m) inside, the outliers' 10 and 180 m not.
  o.range.reset();
  p = PlanMatch(with_lidar.scene(), with_lidar.cams(), "v0", o, false, &kSweep, with_lidar);
  EXPECT_EQ(p.range.source, "lidar z percentiles 0.1-99.9");
  EXPECT_LT(p.range.min, 88);
  EXPECT_GT(p.range.max, 100);
  EXPECT_GT(p.range.min, 70);
  EXPECT_LT(p.range.max, 120);

  // No Lidar: SIFT matches of the textured plane, all at 100 m.
  const PlaneScene no_lidar({0, 10, -10}, /*lidar=*/false);
  p = PlanMatch(no_lidar.scene(), no_lidar.cams(), "v0", o, false, &kSweep, no_lidar);
  EXPECT_EQ(p.range.source.rfind("sift (", 0), 0u) << p.range.source;
  EXPECT_LT(p.range.min, 100);
  EXPECT_GT(p.range.max, 100);
  EXPECT_EQ(p.ToJson()["range"]["source"], p.range.source);

  o.range = std::make_pair(120.0, 80.0);
  EXPECT_INPUT_ERROR(PlanMatch(no_lidar.scene(), no_lidar.cams(), "v0", o, false, &kSweep, no_lidar),
                     "--depth-range");
  o.range = std::make_pair(-5.0, 80.0);
  EXPECT_INPUT_ERROR(PlanMatch(no_lidar.scene(), no_lidar.cams(), "v0", o, false, &kSweep, no_lidar),
                     "depths must be > 0");
}

TEST(PlanMatch, ChoosesQueriesByOverlapAndBaseToHeight) {
  // B/H at 100 m: x = 1 -> 0.01 (below 0.05), 10 -> 0.1, 30 -> 0.3, 45 -> 0.45; 400 sees nothing.
  const PlaneScene s({0, 1, 10, 30, 45, 400}, true);
  MatchPlanOptions o;
  o.range = std::make_pair(90.0, 110.0);
  MatchPlan p = PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s);
  ASSERT_EQ(p.queries.size(), 3u);
  // The score (overlap discounted as B/H strays from 0.3) ranks x = 10 (more overlap) against 30
  // (B/H 0.3); the too-short and the blind baselines are out, each with its reason.
  for (const auto& c : p.view_candidates) {
    if (c["id"] == "v1") EXPECT_NE(c["reason"].get<std::string>().find("B/H"), std::string::npos) << c;
    if (c["id"] == "v5") EXPECT_NE(c["reason"].get<std::string>().find("overlap"), std::string::npos) << c;
  }
  for (int q : p.queries) EXPECT_TRUE(q == 2 || q == 3 || q == 4) << q;

  o.selection.count = 1;
  p = PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s);
  ASSERT_EQ(p.queries.size(), 1u);
  bool not_best = false;
  for (const auto& c : p.view_candidates) not_best |= c.value("reason", "").find("not among the 1 best") == 0;
  EXPECT_TRUE(not_best);

  // Given views are used whatever their B/H, but must overlap; the reference is refused.
  o.views = {"v1"};
  p = PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s);
  EXPECT_EQ(p.query_ids, std::vector<std::string>{"v1"});
  o.views = {"v1", "v5"};
  EXPECT_INPUT_ERROR(PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s), "'v5' does not overlap");
  o.views = {"v0"};
  EXPECT_INPUT_ERROR(PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s), "the reference itself");
  o.views = {"nope"};
  EXPECT_INPUT_ERROR(PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s), "'nope' is not an image");
  o.views.clear();
  EXPECT_INPUT_ERROR(PlanMatch(s.scene(), s.cams(), "v9", o, false, &kSweep, s), "--ref");

  // No query within the window: the message says how to widen it.
  o.selection.min_base_to_height = 0.5;
  o.selection.max_base_to_height = 0.55;
  EXPECT_INPUT_ERROR(PlanMatch(s.scene(), s.cams(), "v0", o, false, &kSweep, s), "widen --bh");
}

TEST(PlanMatch, PriorsOnlyForLearnedSimilarities) {
  const PlaneScene s({0, 10, -10}, true);
  MatchPlanOptions o;
  o.range = std::make_pair(90.0, 110.0);
  o.prior = PriorKind::kEpipolar;
  MatchPlan p = PlanMatch(s.scene(), s.cams(), "v0", o, /*learned=*/false, &kSweep, s);
  EXPECT_TRUE(p.priors.empty());
  ASSERT_EQ(p.notes.size(), 1u);
  EXPECT_NE(p.notes[0].find("learned features only"), std::string::npos);
  p = PlanMatch(s.scene(), s.cams(), "v0", o, /*learned=*/true, &kSweep, s);
  EXPECT_EQ(p.priors.size(), p.queries.size());
  EXPECT_EQ(p.prior_pairs.size(), p.queries.size());
  EXPECT_TRUE(p.notes.empty());
}

TEST(PlanMatch, TilesAlignToThePyramid) {
  // 5 levels of 64-pixel sweep blocks: region origins on multiples of 16 x 64 = 1024.
  TileWindow t = AlignTile({1500, 2100, 1000, 800}, 64, 6000, 4000, 5, 64);
  EXPECT_EQ(t.rx0, 1024);  // 1500 - 64 down to 1024
  EXPECT_EQ(t.ry0, 1024);  // 2100 - 64 = 2036, below 2048
  EXPECT_EQ(t.rx0 + t.rw, 1500 + 1000 + 64);
  EXPECT_EQ(t.ry0 + t.rh, 2100 + 800 + 64);
  t = AlignTile({5900, 3900, 100, 100}, 64, 6000, 4000, 3, 64);  // clipped at the image's edge
  EXPECT_EQ(t.rx0, 5632);  // 5836 down to a multiple of 4 x 64
  EXPECT_EQ(t.rx0 + t.rw, 6000);
  EXPECT_INPUT_ERROR(AlignTile({5900, 0, 200, 100}, 64, 6000, 4000, 5, 64), "not inside");

  const PlaneScene s({0, 10, -10}, true);
  MatchPlanOptions o;
  o.range = std::make_pair(90.0, 110.0);
  o.tile = TileRequest{60, 40, 100, 80};
  o.tile_margin = 16;
  MatchOptions sweep;
  sweep.pyramid.levels = 2;
  sweep.sweep.tile = 16;
  const MatchPlan p = PlanMatch(s.scene(), s.cams(), "v0", o, false, &sweep, s);
  ASSERT_TRUE(p.tile && p.whole);
  EXPECT_EQ(p.tile->rx0, 32);  // (60 - 16) down to a multiple of 2 x 16
  EXPECT_EQ(p.ref_camera->Width(), p.tile->rw);
  EXPECT_EQ(p.ToJson()["region"]["x0"], 32);
  EXPECT_INPUT_ERROR(PlanMatch(s.scene(), s.cams(), "v0", o, false, /*sweep=*/nullptr, s), "--tile");
}

}  // namespace
}  // namespace dimkit::matching
