#include "matching/plan.h"

#include <algorithm>
#include <limits>

#include "core/error.h"

namespace dimkit::matching {
using nlohmann::json;

void MatchPlanOptions::Check() const {
  selection.Check();
  DIMKIT_REQUIRE(range_sift_images >= 1, "range_sift_images: expected >= 1, got ", range_sift_images);
  DIMKIT_REQUIRE(tile_margin >= 0, "--tile-margin: expected >= 0, got ", tile_margin);
  consistency.Check();  // the range, given or found, is checked where it is chosen
}

TileWindow AlignTile(const TileRequest& r, int margin, int width, int height, int levels, int block) {
  TileWindow t{r.x0, r.y0, r.width, r.height};
  DIMKIT_REQUIRE(t.w > 0 && t.h > 0 && t.x0 >= 0 && t.y0 >= 0 && t.x0 + t.w <= width && t.y0 + t.h <= height,
                 "--tile ", r.x0, ",", r.y0, ",", r.width, ",", r.height, ": not inside the ", width, " x ", height,
                 " reference image");
  DIMKIT_REQUIRE(margin >= 0, "--tile-margin: expected >= 0, got ", margin);
  const int align = (1 << (levels - 1)) * block;
  t.rx0 = std::max(0, t.x0 - margin) / align * align;
  t.ry0 = std::max(0, t.y0 - margin) / align * align;
  t.rw = std::min(width, t.x0 + t.w + margin) - t.rx0;
  t.rh = std::min(height, t.y0 + t.h + margin) - t.ry0;
  return t;
}

namespace {

// The explicit queries (--views), checked against the scene; nullopt when none is given.
std::optional<std::vector<int>> ExplicitViews(const Scene& scene, int ref, const std::vector<std::string>& ids) {
  if (ids.empty()) return std::nullopt;
  std::vector<int> v;
  for (const std::string& id : ids) {
    const int i = scene.FindImage(id);
    DIMKIT_REQUIRE(i >= 0, "--views: '", id, "' is not an image of ", scene.source_path);
    DIMKIT_REQUIRE(i != ref, "--views: '", id, "' is the reference itself");
    v.push_back(i);
  }
  return v;
}

// The range to search: given, else the Lidar's robust box seen from the reference, else sparse
// SIFT matches with the explicit views (or up to range_sift_images other images).
ValueRange ChooseRange(const Scene& scene, const std::vector<std::shared_ptr<const Camera>>& cams, int ref,
                       const std::optional<std::vector<int>>& views, const MatchPlanOptions& o,
                       const SceneData& data) {
  const Camera& ref_cam = *cams[size_t(ref)];
  ValueRange r;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> box;
  if (!o.range && !data.Dem()) {
    if (std::unique_ptr<PointStream> lidar = data.Lidar()) box = RobustCloudBox(lidar.get());
  }
  std::optional<std::pair<double, double>> from_box;
  if (box) from_box = ValueRangeFromBox(ref_cam, box->first, box->second);
  if (o.range) {
    std::tie(r.min, r.max) = *o.range;
    r.source = "--depth-range";
  } else if (const Terrain* dem = data.Dem()) {
    std::tie(r.min, r.max) = ValueRangeFromTerrain(ref_cam, *dem, o.dem_margin);
    r.source = StrCat(dem->Describe(), " +- ", o.dem_margin, " m");
  } else if (from_box) {
    std::tie(r.min, r.max) = *from_box;
    r.source = "lidar z percentiles 0.1-99.9";
  } else {
    std::vector<int> with = views ? *views : std::vector<int>{};
    for (size_t i = 0; !views && i < scene.images.size() && int(with.size()) < o.range_sift_images; ++i)
      if (int(i) != ref) with.push_back(int(i));
    DIMKIT_REQUIRE(!with.empty(), scene.source_path, ": the scene has no image besides the reference");
    const Image8 ref8 = data.Grey8(ref);
    std::vector<Image8> imgs;
    for (int i : with) imgs.push_back(data.Grey8(i));
    std::vector<MatchView> mv;
    for (size_t k = 0; k < with.size(); ++k) mv.push_back({&imgs[k], cams[size_t(with[k])].get()});
    int n = 0;
    std::tie(r.min, r.max) = ValueRangeFromMatches(
        {&ref8, &ref_cam}, mv, StrCat("reference ", scene.images[size_t(ref)].id, " (no Lidar, no --depth-range)"), &n);
    r.source = StrCat("sift (", n, " matches with ", with.size(), " images)");
  }
  DIMKIT_REQUIRE(r.min < r.max, "--depth-range: empty or inverted range [", r.min, ", ", r.max, "]");
  if (!ref_cam.ValueIsHeight())
    DIMKIT_REQUIRE(r.min > 0, "--depth-range: depths must be > 0, got [", r.min, ", ", r.max, "]");
  r.mid = ref_cam.ValueIsHeight() ? 0.5 * (r.min + r.max) : 2.0 / (1.0 / r.min + 1.0 / r.max);
  return r;
}

}  // namespace

MatchPlan PlanMatch(const Scene& scene, const std::vector<std::shared_ptr<const Camera>>& cams,
                    const std::string& ref_id, const MatchPlanOptions& o, bool learned,
                    const MatchOptions* sweep, const SceneData& data) {
  o.Check();
  DIMKIT_REQUIRE(sweep || !o.tile, "--tile: only the multi-view sweep matches tiles");
  DIMKIT_CHECK(cams.size() == scene.images.size());
  MatchPlan p;
  p.ref = scene.FindImage(ref_id);
  DIMKIT_REQUIRE(p.ref >= 0, "--ref: '", ref_id, "' is not an image of ", scene.source_path);
  p.ref_id = ref_id;
  p.prior = o.prior;
  p.consistency = o.consistency;
  const std::optional<std::vector<int>> views = ExplicitViews(scene, p.ref, o.views);
  const Camera& ref_cam = *cams[size_t(p.ref)];
  p.range = ChooseRange(scene, cams, p.ref, views, o, data);

  // The queries: every other image, or the explicit ones, ranked by overlap and B/H.
  std::vector<const Camera*> others;
  std::vector<int> other_index;
  for (size_t i = 0; i < scene.images.size(); ++i)
    if (int(i) != p.ref && (!views || std::count(views->begin(), views->end(), int(i)))) {
      others.push_back(cams[i].get());
      other_index.push_back(int(i));
    }
  ViewSelectionOptions sel = o.selection;
  if (views) {
    // Given views are all used, whatever their B/H; they must still overlap.
    sel.count = static_cast<int>(others.size());
    sel.min_base_to_height = 0;
    sel.max_base_to_height = std::numeric_limits<double>::infinity();
  }
  p.view_candidates = json::array();
  for (const ViewCandidate& c : ChooseViews(ref_cam, others, p.range.mid, sel)) {
    const std::string& id = scene.images[size_t(other_index[size_t(c.index)])].id;
    p.view_candidates.push_back(c.ToJson(id));
    if (c.chosen) {
      p.queries.push_back(other_index[size_t(c.index)]);
    } else if (views) {
      throw InputError(StrCat("--views: '", id, "' does not overlap the reference ", ref_id, " (", c.reason, ")"));
    }
  }
  DIMKIT_REQUIRE(!p.queries.empty(), "no query overlaps the reference ", ref_id, " within the B/H window [",
                 sel.min_base_to_height, ", ", sel.max_base_to_height, "] and overlap >= ", sel.min_overlap,
                 ": give --views or widen --bh");
  for (int i : p.queries) {
    p.query_ids.push_back(scene.images[size_t(i)].id);
    p.query_cameras.push_back(cams[size_t(i)].get());
  }

  // Tiled: the reference becomes the window's camera; the whole one sizes the search.
  p.ref_camera = cams[size_t(p.ref)];
  if (o.tile) {
    DIMKIT_REQUIRE(!(learned && o.prior == PriorKind::kHomography),
                   "--tile: the homography prior is fitted on the whole reference; use --prior epipolar or none "
                   "with tiles");
    p.whole = cams[size_t(p.ref)];
    p.tile = AlignTile(*o.tile, o.tile_margin, p.whole->Width(), p.whole->Height(),
                       EffectiveLevels(p.whole->Width(), p.whole->Height(), sweep->pyramid), sweep->sweep.tile);
    p.ref_camera = CropCamera(p.whole, p.tile->rx0, p.tile->ry0, p.tile->rw, p.tile->rh);
  }

  // Geometry priors, one per query: they shape the learned features (NCC runs natively).
  if (o.prior != PriorKind::kNone && learned) {
    const Image8 ref8 = o.prior == PriorKind::kHomography ? data.Grey8(p.ref) : Image8();
    for (size_t k = 0; k < p.queries.size(); ++k) {
      const std::string pair = StrCat(ref_id, "-", p.query_ids[k]);
      std::shared_ptr<const PairPrior> prior;
      if (o.prior == PriorKind::kEpipolar)
        prior = MakeEpipolarPrior(*p.ref_camera, *p.query_cameras[k], o.rotate, p.range.mid, pair);
      else
        prior = MakeHomographyPrior(ref8, *p.ref_camera, data.Grey8(p.queries[k]), *p.query_cameras[k], o.rotate,
                                    p.range.mid, pair);
      json pj = prior->ToJson();
      pj["query"] = p.query_ids[k];
      p.prior_pairs.push_back(pj);
      p.priors.push_back(std::move(prior));
    }
  } else if (o.prior != PriorKind::kNone) {
    p.notes.push_back(StrCat("--prior ", ToString(o.prior),
                             " shapes learned features only; NCC is computed in the native geometry"));
  }
  if (sweep)
    p.finest = MakeHypotheses(p.whole ? *p.whole : *p.ref_camera, p.query_cameras, p.range.min, p.range.max,
                              sweep->hypotheses);
  return p;
}

int64_t MatchPlan::EstimateBytes(const MatchOptions& options) const {
  return EstimateMatchBytes(ref_camera->Width(), ref_camera->Height(), int(queries.size()), finest.count, options);
}

json MatchPlan::ToJson() const {
  json j = {{"reference", ref_id},
            {"value", ValueIsHeight() ? "height" : "depth"},
            {"prior", ToString(prior)},
            {"prior_pairs", prior_pairs},
            {"queries", query_ids},
            {"view_candidates", view_candidates},
            {"range", {{"min", range.min}, {"max", range.max}, {"source", range.source}}},
            {"hypotheses", finest.count}};
  if (tile) {
    j["tile"] = {{"x0", tile->x0}, {"y0", tile->y0}, {"width", tile->w}, {"height", tile->h}};
    j["region"] = {{"x0", tile->rx0}, {"y0", tile->ry0}, {"width", tile->rw}, {"height", tile->rh}};
    j["image_size"] = {whole->Width(), whole->Height()};
  }
  return j;
}

MatchRunResult RunMatchPlan(const MatchPlan& plan, const RasterF& reference, const std::vector<RasterF>& queries,
                            const MatchOptions& options, const SimilarityFactory& factory,
                            const std::vector<DepthMap>* query_values, const LevelCallback& on_level, bool progress) {
  DIMKIT_CHECK(queries.size() == plan.queries.size());
  DIMKIT_CHECK(!query_values || query_values->size() == plan.queries.size());
  std::vector<View> qviews;
  for (size_t k = 0; k < queries.size(); ++k)
    qviews.push_back({&queries[k], plan.query_cameras[k], nullptr, 0, 0, plan.query_ids[k]});
  View ref{&reference, plan.ref_camera.get(), plan.whole.get(), plan.tile ? plan.tile->rx0 : 0,
           plan.tile ? plan.tile->ry0 : 0, plan.ref_id};
  MatchRunResult r;
  r.match = MatchMultiView(ref, qviews, plan.range.min, plan.range.max, options, factory, on_level, progress);
  if (query_values) {
    std::vector<ConsistencyView> cv;
    for (size_t k = 0; k < queries.size(); ++k) cv.push_back({&(*query_values)[k], plan.query_cameras[k]});
    const ConsistencyOptions& c = plan.consistency;
    const ConsistencyStats st = FilterByConsistency(&r.match.value, *plan.ref_camera, cv, c);
    r.consistency = {{"max_reprojection_px", c.max_reprojection_px}, {"max_relative_value", c.max_relative_value},
                     {"max_height_m", c.max_height_m}, {"min_agreeing", c.min_agreeing}, {"checked", st.checked},
                     {"kept", st.kept}, {"removed", st.removed}};
  }
  for (float v : r.match.value.Vector()) r.valid += IsValid(v);
  return r;
}

json MatchRunResult::ToJson() const {
  json levels = json::array();
  for (const LevelReport& l : match.levels) levels.push_back(l.ToJson());
  json j = {{"levels", levels}, {"valid_pixels", valid},
            {"pixels", int64_t(match.value.Width()) * match.value.Height()}};
  j["consistency"] = consistency;
  return j;
}

}  // namespace dimkit::matching
