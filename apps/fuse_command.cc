// dimkit fuse SCENE.json --ref ID --out DEPTH.tif [--views id,id] ...
//
// Late fusion: a two-view depth map of the reference with each query (stereo on the rectified
// pair, mapped back), then the per-pixel median of the depths that agree.
#include <chrono>
#include <filesystem>
#include <iomanip>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/gt_report.h"
#include "apps/match_common.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "matching/fusion.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct FuseArgs {
  std::string scene, ref, out, views, depth_range, pairs_dir, sidecar;
  std::string similarity = "ncc", model, aggregation = "mean";
  int window = 5, learned_from = 4;
  matching::MatchOptions options;
  matching::ViewSelectionOptions selection;
  matching::FuseOptions fuse;
  std::string bh = "0.05,0.6";
};

void RunFuse(FuseArgs& a, std::ostream& out, std::ostream& err) {
  const auto t0 = std::chrono::steady_clock::now();
  FinishMatcherOptions(&a.options, a.aggregation, a.window);
  std::tie(a.selection.min_base_to_height, a.selection.max_base_to_height) = ParseMinMax(a.bh, "--bh");
  a.selection.Check();
  a.fuse.Check();
  const std::string ext = fs::path(a.out).extension().string();
  DIMKIT_REQUIRE(ext == ".tif" || ext == ".tiff" || ext == ".pfm", "--out ", a.out, ": expected a .tif or .pfm file name");
  double feature_seconds = 0;
  json model_json;
  std::optional<matching::LearnedSetup> learned =
      LoadSimilarity(a.similarity, a.model, a.learned_from, a.options.ncc, &feature_seconds, &model_json);
  const MatchInputs in = PrepareMatch(a.scene, a.ref, a.views, a.depth_range, a.selection);
  const Camera& ref_cam = *in.cams[in.ref];
  DIMKIT_REQUIRE(!ref_cam.ValueIsHeight(), "fuse: reference '", a.ref,
                 "' is an RPC image; late fusion rectifies pinhole pairs only (use dimkit match)");
  for (int i : in.chosen)
    DIMKIT_REQUIRE(!in.cams[i]->ValueIsHeight(), "fuse: query '", in.scene.images[i].id,
                   "' is an RPC image; late fusion rectifies pinhole pairs only");
  const RasterF ref_img = io::ReadGreyAs8Bit(in.scene.images[in.ref].image_path);
  std::vector<DepthMap> maps;
  json pairs = json::array();
  for (size_t k = 0; k < in.chosen.size(); ++k) {
    const int i = in.chosen[k];
    const std::string id = in.scene.images[i].id, pair = a.ref + "-" + id;
    const RasterF q = io::ReadGreyAs8Bit(in.scene.images[i].image_path);
    const auto tp = std::chrono::steady_clock::now();
    matching::PairDepthInfo info;
    // A fresh factory per pair: its caches know images by address.
    const matching::SimilarityFactory factory = learned ? matching::MakeLearnedFactory(*learned) : nullptr;
    maps.push_back(matching::PairwiseDepth({&ref_img, &ref_cam}, {&q, in.cams[i].get()}, in.range.first,
                                           in.range.second, a.options, factory, pair, &info));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tp).count();
    json pj = info.ToJson();
    pj["query"] = id;
    pj["seconds"] = s;
    if (!a.pairs_dir.empty()) {
      const std::string f = (fs::path(a.pairs_dir) / (pair + ".tif")).string();
      io::WriteFloatRaster(f, maps.back());
      pj["depth"] = fs::absolute(f).string();
    }
    pairs.push_back(pj);
    err << "fuse " << pair << ": disparities " << info.dmin << "-" << info.dmax << ", "
        << std::fixed << std::setprecision(1) << 100.0 * info.valid / (double(ref_cam.Width()) * ref_cam.Height())
        << " % of the reference, " << s << " s\n";
  }
  std::vector<const DepthMap*> ptrs;
  for (const auto& m : maps) ptrs.push_back(&m);
  matching::FuseStats st;
  RasterF fused = matching::FuseDepths(ptrs, a.fuse, &st);
  fused.SetGeo(io::ReadRasterInfo(in.scene.images[in.ref].image_path).geo);
  io::WriteFloatRaster(a.out, fused);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json chosen_ids = json::array();
  for (int i : in.chosen) chosen_ids.push_back(in.scene.images[i].id);
  const double pixels = double(fused.Width()) * fused.Height();
  json j = {{"dimkit", "fuse"}, {"version", "0.1.0"}, {"scene", fs::absolute(a.scene).string()},
            {"reference", a.ref}, {"value", "depth"}, {"output", fs::absolute(a.out).string()},
            {"similarity", a.similarity}, {"model", model_json}, {"feature_seconds", feature_seconds},
            {"queries", chosen_ids}, {"view_candidates", in.views_json},
            {"range", {{"min", in.range.first}, {"max", in.range.second}, {"source", in.range_source}}},
            {"fusion", {{"tolerance", a.fuse.tolerance}, {"min_agree", a.fuse.min_agree}, {"fused", st.fused},
                        {"disagreed", st.disagreed}, {"unseen", st.unseen}}},
            {"pairs", pairs}, {"options", a.options.ToJson()}, {"valid_pixels", st.fused},
            {"pixels", int64_t(pixels)}, {"seconds", seconds}, {"inputs", {{"scene", HashFile(a.scene)}}}};
  const std::string sidecar = a.sidecar.empty() ? fs::path(a.out).replace_extension(".json").string() : a.sidecar;
  io::WriteJsonFile(sidecar, j);
  out << "fuse " << a.ref << ": " << in.chosen.size() << " pairs, " << std::fixed << std::setprecision(1)
      << 100.0 * st.fused / pixels << " % fused, " << 100.0 * st.disagreed / pixels << " % without agreement, "
      << std::setprecision(2) << seconds << " s -> " << a.out << "\n";
}

}  // namespace

void SetupFuse(CLI::App* sub, std::ostream* out, std::ostream* err) {
  auto a = std::make_shared<FuseArgs>();
  sub->add_option("scene", a->scene, "scene manifest (JSON)")->required();
  sub->add_option("--ref", a->ref, "id of the reference image")->required();
  sub->add_option("--out", a->out, "fused depth raster, .tif or .pfm")->required();
  sub->add_option("--views", a->views, "query image ids, comma separated (default: chosen automatically)");
  sub->add_option("--num-views", a->selection.count, "queries chosen automatically, at most")->capture_default_str();
  sub->add_option("--bh", a->bh, "B/H window of automatic choice, MIN,MAX")->capture_default_str();
  sub->add_option("--min-overlap", a->selection.min_overlap, "share of the reference a query must see")->capture_default_str();
  sub->add_option("--depth-range", a->depth_range, "MIN,MAX depth, metres (default: Lidar bounds, else SIFT matches)");
  sub->add_option("--tolerance", a->fuse.tolerance, "relative depth agreement of the pairwise maps")->capture_default_str();
  sub->add_option("--min-agree", a->fuse.min_agree, "pairwise depths that must agree (capped by the pairs)")->capture_default_str();
  sub->add_option("--pairs-dir", a->pairs_dir, "also write each pairwise depth map here (<ref>-<query>.tif)");
  sub->add_option("--sidecar", a->sidecar, "JSON sidecar (default: --out with .json)");
  AddSimilarityFlags(sub, &a->similarity, &a->model, &a->learned_from);
  AddMatcherFlags(sub, &a->options, &a->aggregation, &a->window);
  sub->footer(
      "Late fusion, the baseline of MV-DeepSimNets: stereo on each rectified (reference, query) pair,\n"
      "mapped back to the reference, then the median of the depths within --tolerance of the median.\n"
      "Examples:\n"
      "  dimkit fuse data-samples/default/truth/scene.json --ref v02 --views v01,v03 --out v02_late.tif\n"
      "  dimkit fuse scene.json --ref v02 --similarity cosine --model models/m/model.json --out v02_late.tif");
  sub->callback([a, out, err] { RunFuse(*a, *out, *err); });
}

}  // namespace dimkit::apps
