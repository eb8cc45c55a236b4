// dimkit match SCENE.json --ref ID --out DEPTH.tif [--views id,id] ...
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/gt_report.h"
#include "apps/match_common.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "matching/consistency.h"
#include "matching/pyramid.h"
#include "matching/views.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct MatchArgs {
  std::string scene, ref, out, views, confidence, sidecar, depth_range;
  std::string prior = "none", similarity = "ncc", model, aggregation = "mean", rotate = "auto";
  int window = 5;
  int learned_from = 4;
  double max_memory_gb = 0;
  matching::MatchOptions options;
  matching::ViewSelectionOptions selection;
  std::string consistency_dir;
  matching::ConsistencyOptions consistency;
  std::string bh = "0.05,0.6";
  std::string tile;      // X0,Y0,W,H
  int tile_margin = 64;  // px of context around the tile
};

// The window a tile is matched in: the tile grown by the margin, clipped to the image, its origin
// moved down to a multiple of 2^(levels - 1) x the sweep's block size, so that every pyramid
// level's pixels, and the sweep's blocks over them, are the whole image's: the arithmetic, and
// so the numbers, are then the untiled run's away from the region's edges.
struct TileWindow {
  int x0 = 0, y0 = 0, w = 0, h = 0;       // the tile (what the mosaic keeps)
  int rx0 = 0, ry0 = 0, rw = 0, rh = 0;   // the region matched
};

TileWindow PlanTile(const std::string& spec, int margin, int width, int height, int levels, int block) {
  const std::vector<int> v = ParseInts(spec, 4, "--tile", "X0,Y0,W,H");
  TileWindow t{v[0], v[1], v[2], v[3]};
  DIMKIT_REQUIRE(t.w > 0 && t.h > 0 && t.x0 >= 0 && t.y0 >= 0 && t.x0 + t.w <= width && t.y0 + t.h <= height,
                 "--tile ", spec, ": not inside the ", width, " x ", height, " reference image");
  DIMKIT_REQUIRE(margin >= 0, "--tile-margin: expected >= 0, got ", margin);
  const int align = (1 << (levels - 1)) * block;
  t.rx0 = std::max(0, t.x0 - margin) / align * align;
  t.ry0 = std::max(0, t.y0 - margin) / align * align;
  t.rw = std::min(width, t.x0 + t.w + margin) - t.rx0;
  t.rh = std::min(height, t.y0 + t.h + margin) - t.ry0;
  return t;
}

void RunMatch(MatchArgs& a, std::ostream& out, std::ostream& err) {
  const auto t_start = std::chrono::steady_clock::now();
  FinishMatcherOptions(&a.options, a.aggregation, a.window);
  std::tie(a.selection.min_base_to_height, a.selection.max_base_to_height) = ParseMinMax(a.bh, "--bh");
  a.selection.Check();
  DIMKIT_REQUIRE(a.prior == "none" || a.prior == "epipolar" || a.prior == "homography",
                 "--prior: expected epipolar, homography or none, got '", a.prior, "'");
  double feature_seconds = 0;
  json model_json;
  std::optional<matching::LearnedSetup> learned =
      LoadSimilarity(a.similarity, a.model, a.learned_from, a.options.ncc, &feature_seconds, &model_json);
  const matching::Rotate rotate = matching::ParseRotate(a.rotate);
  const std::string ext = fs::path(a.out).extension().string();
  DIMKIT_REQUIRE(ext == ".tif" || ext == ".tiff" || ext == ".pfm", "--out ", a.out,
                 ": expected a .tif or .pfm file name");

  MatchInputs in = PrepareMatch(a.scene, a.ref, a.views, a.depth_range, a.selection);
  const Scene& scene = in.scene;
  const int ref = in.ref;
  // Tiled: the reference becomes the window's camera; the whole one sizes the search.
  std::shared_ptr<const Camera> whole;
  TileWindow tile;
  if (!a.tile.empty()) {
    DIMKIT_REQUIRE(!(learned && a.prior == "homography"), "--tile: the homography prior is fitted on the whole "
                                                          "reference; use --prior epipolar or none with tiles");
    whole = std::shared_ptr<const Camera>(std::move(in.cams[size_t(ref)]));
    tile = PlanTile(a.tile, a.tile_margin, whole->Width(), whole->Height(),
                    matching::EffectiveLevels(whole->Width(), whole->Height(), a.options.pyramid), a.options.sweep.tile);
    in.cams[size_t(ref)] = CropCamera(whole, tile.rx0, tile.ry0, tile.rw, tile.rh);
  }
  const std::vector<std::unique_ptr<Camera>>& cams = in.cams;
  const Camera& ref_cam = *cams[ref];
  const char* unit = ref_cam.ValueIsHeight() ? "height" : "depth";
  const std::pair<double, double> range = in.range;
  const std::string& range_source = in.range_source;
  const double mid = in.mid;
  const std::vector<int>& chosen = in.chosen;
  const json& views_json = in.views_json;
  std::vector<const Camera*> qcams;
  for (int i : chosen) qcams.push_back(cams[i].get());
  // The queries' own depth maps for the consistency check: all present before any work.
  std::vector<std::string> consistency_files;
  if (!a.consistency_dir.empty()) {
    a.consistency.Check();
    for (int i : chosen) {
      const std::string f = (fs::path(a.consistency_dir) / (scene.images[i].id + ".tif")).string();
      DIMKIT_REQUIRE(fs::exists(f), "--consistency: ", f, " is missing (the depth map of query '",
                     scene.images[i].id, "', from dimkit match --ref ", scene.images[i].id, ")");
      const io::RasterInfo info = io::ReadRasterInfo(f);
      DIMKIT_REQUIRE(info.width == cams[i]->Width() && info.height == cams[i]->Height(), f, " is ",
                     info.width, "x", info.height, " but image '", scene.images[i].id, "' is ",
                     cams[i]->Width(), "x", cams[i]->Height());
      consistency_files.push_back(f);
    }
  }
  // Geometry priors, one per query: they shape the learned features (NCC runs natively).
  json priors_json = json::array();
  if (a.prior != "none" && learned) {
    const Image8 ref8 = a.prior == "homography" ? io::ReadGrey8(scene.images[ref].image_path) : Image8();
    for (int i : chosen) {
      const std::string pair = StrCat(a.ref, "-", scene.images[i].id);
      std::shared_ptr<const matching::PairPrior> p;
      if (a.prior == "epipolar")
        p = matching::MakeEpipolarPrior(ref_cam, *cams[i], rotate, mid, pair);
      else
        p = matching::MakeHomographyPrior(ref8, ref_cam, io::ReadGrey8(scene.images[i].image_path), *cams[i],
                                          rotate, mid, pair);
      json pj = p->ToJson();
      pj["query"] = scene.images[i].id;
      priors_json.push_back(pj);
      learned->priors.push_back(std::move(p));
    }
  } else if (a.prior != "none") {
    err << "dimkit match: note: --prior " << a.prior
        << " shapes learned features only; NCC is computed in the native geometry\n";
  }
  const matching::SimilarityFactory factory = learned ? matching::MakeLearnedFactory(*learned) : nullptr;
  const matching::Hypotheses finest =
      matching::MakeHypotheses(whole ? *whole : ref_cam, qcams, range.first, range.second, a.options.hypotheses);
  CheckMemory(matching::EstimateMatchBytes(ref_cam.Width(), ref_cam.Height(), int(chosen.size()),
                                           finest.count, a.options),
              a.max_memory_gb, StrCat("matching ", a.ref, " with ", chosen.size(), " queries"));

  // The work.
  const RasterF ref8 = whole ? io::ReadGreyAs8Bit(scene.images[ref].image_path, tile.rx0, tile.ry0, tile.rw, tile.rh)
                              : io::ReadGreyAs8Bit(scene.images[ref].image_path);
  std::vector<RasterF> qimgs;
  for (int i : chosen) qimgs.push_back(io::ReadGreyAs8Bit(scene.images[i].image_path));
  std::vector<matching::View> qviews;
  for (size_t k = 0; k < chosen.size(); ++k) qviews.push_back({&qimgs[k], cams[chosen[k]].get()});
  const matching::MatchResult r = matching::MatchMultiView(
      {&ref8, &ref_cam, whole.get(), tile.rx0, tile.ry0}, qviews, range.first, range.second, a.options, factory,
      LevelPrinter(&err, "match"), Progress::DefaultEnabled());

  RasterF value = r.value;
  json consistency_json = nullptr;
  if (!consistency_files.empty()) {
    std::vector<DepthMap> qd;
    for (const std::string& f : consistency_files) qd.push_back(io::ReadFloatRaster(f));
    std::vector<matching::ConsistencyView> cv;
    for (size_t k = 0; k < chosen.size(); ++k) cv.push_back({&qd[k], cams[chosen[k]].get()});
    const matching::ConsistencyStats st = matching::FilterByConsistency(&value, ref_cam, cv, a.consistency);
    consistency_json = {{"dir", fs::absolute(a.consistency_dir).string()},
                        {"max_reprojection_px", a.consistency.max_reprojection_px},
                        {"max_relative_value", a.consistency.max_relative_value},
                        {"max_height_m", a.consistency.max_height_m},
                        {"min_agreeing", a.consistency.min_agreeing}, {"checked", st.checked},
                        {"kept", st.kept}, {"removed", st.removed}};
  }
  // Outputs, each written whole or not at all.
  std::optional<GeoReference> geo = io::ReadRasterInfo(scene.images[ref].image_path).geo;
  if (geo && whole) geo = geo->Shifted(tile.rx0, tile.ry0);  // the region's origin
  value.SetGeo(geo);
  io::WriteFloatRaster(a.out, value);
  if (!a.confidence.empty()) io::WriteFloatRaster(a.confidence, r.confidence);
  int64_t valid = 0;
  for (float v : value.Vector()) valid += IsValid(v);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  json chosen_ids = json::array();
  for (int i : chosen) chosen_ids.push_back(scene.images[i].id);
  json j = {{"dimkit", "match"}, {"version", "0.1.0"},
            {"scene", fs::absolute(a.scene).string()}, {"reference", a.ref},
            {"value", unit}, {"output", fs::absolute(a.out).string()},
            {"prior", a.prior}, {"prior_pairs", priors_json}, {"similarity", a.similarity}, {"model", model_json},
            {"feature_seconds", feature_seconds},
            {"aggregation", matching::ToString(a.options.sweep.aggregation)},
            {"queries", chosen_ids}, {"view_candidates", views_json},
            {"range", {{"min", range.first}, {"max", range.second}, {"source", range_source}}},
            {"hypotheses", finest.count}, {"options", a.options.ToJson()},
            {"view_selection", {{"num_views", a.selection.count},
                                {"bh", {a.selection.min_base_to_height, a.selection.max_base_to_height}},
                                {"min_overlap", a.selection.min_overlap}}},
            {"levels", LevelsJson(r)}, {"valid_pixels", valid},
            {"pixels", int64_t(value.Width()) * value.Height()}, {"seconds", seconds},
            {"inputs", {{"scene", HashFile(a.scene)}}}};
  if (!a.confidence.empty()) j["confidence"] = fs::absolute(a.confidence).string();
  if (whole) {
    j["tile"] = {{"x0", tile.x0}, {"y0", tile.y0}, {"width", tile.w}, {"height", tile.h}};
    j["region"] = {{"x0", tile.rx0}, {"y0", tile.ry0}, {"width", tile.rw}, {"height", tile.rh}};
    j["image_size"] = {whole->Width(), whole->Height()};
    j["tile_margin"] = a.tile_margin;
  }
  j["consistency"] = consistency_json;
  const std::string sidecar = a.sidecar.empty() ? fs::path(a.out).replace_extension(".json").string() : a.sidecar;
  io::WriteJsonFile(sidecar, j);
  out << "match " << a.ref << ": " << chosen.size() << " queries, " << unit << " " << range.first
      << "-" << range.second << " m (" << range_source << "), " << finest.count << " hypotheses, "
      << std::fixed << std::setprecision(1) << 100.0 * valid / (double(value.Width()) * value.Height())
      << " % valid, " << std::setprecision(2) << seconds << " s -> " << a.out << "\n";
}

}  // namespace

void SetupMatch(CLI::App* sub, std::ostream* out, std::ostream* err) {
  auto a = std::make_shared<MatchArgs>();
  sub->add_option("scene", a->scene, "scene manifest (JSON)")->required();
  sub->add_option("--ref", a->ref, "id of the reference image")->required();
  sub->add_option("--out", a->out, "depth (pinhole) or height (RPC) raster, .tif or .pfm")->required();
  sub->add_option("--views", a->views, "query image ids, comma separated (default: chosen automatically)");
  sub->add_option("--num-views", a->selection.count, "queries chosen automatically, at most")->capture_default_str();
  sub->add_option("--bh", a->bh, "B/H window of automatic choice, MIN,MAX")->capture_default_str();
  sub->add_option("--min-overlap", a->selection.min_overlap, "share of the reference a query must see")->capture_default_str();
  sub->add_option("--depth-range", a->depth_range,
                  "MIN,MAX depth (or height), metres (default: Lidar bounds, else SIFT matches)");
  sub->add_option("--step-px", a->options.hypotheses.step_px, "largest query-pixel motion per hypothesis step")->capture_default_str();
  sub->add_option("--max-hypotheses", a->options.hypotheses.max_hypotheses, "refuse ranges needing more")->capture_default_str();
  sub->add_option("--prior", a->prior, "geometry prior of learned features: none | epipolar | homography")->capture_default_str();
  sub->add_option("--rotate", a->rotate, "turn pairs so that parallax runs along rows: auto | 0 | 90")->capture_default_str();
  AddSimilarityFlags(sub, &a->similarity, &a->model, &a->learned_from);
  sub->add_option("--confidence", a->confidence, "also write the SGM confidence raster here");
  sub->add_option("--sidecar", a->sidecar, "JSON sidecar (default: --out with .json)");
  sub->add_option("--max-memory", a->max_memory_gb, "GB; refuse a match estimated above (0 = 80 % of RAM)")->capture_default_str();
  sub->add_option("--tile", a->tile,
                  "X0,Y0,W,H: match this tile of the reference only (plus --tile-margin of context); "
                  "the output covers the region matched, the sidecar says where (dimkit mosaic joins tiles)");
  sub->add_option("--tile-margin", a->tile_margin, "px of context matched around a tile")->capture_default_str();
  sub->add_option("--consistency", a->consistency_dir,
                  "folder of the queries' own depth maps (<id>.tif): keep only pixels they confirm");
  sub->add_option("--consistency-px", a->consistency.max_reprojection_px, "round-trip reprojection limit, px")->capture_default_str();
  sub->add_option("--consistency-rel", a->consistency.max_relative_value, "depth agreement, relative")->capture_default_str();
  sub->add_option("--consistency-height", a->consistency.max_height_m, "height agreement (RPC), m")->capture_default_str();
  sub->add_option("--consistency-min", a->consistency.min_agreeing, "queries that must agree")->capture_default_str();
  AddMatcherFlags(sub, &a->options, &a->aggregation, &a->window);
  sub->footer(
      "Examples:\n"
      "  dimkit match data-samples/default/scene.json --ref v00 --out v00_depth.tif\n"
      "  dimkit match scene.json --ref v02 --views v01,v03 --aggregation best-k --best-k 2 \\\n"
      "      --depth-range 60,130 --confidence v02_conf.tif --out v02_depth.tif");
  sub->callback([a, out, err] { RunMatch(*a, *out, *err); });
}

}  // namespace dimkit::apps
