#include "apps/match_common.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <iomanip>
#include <ostream>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "core/progress.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "matching/learned.h"
#include "matching/views.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

void AddMatcherFlags(CLI::App* sub, matching::MatchOptions* o, std::string* aggregation,
                     int* window) {
  sub->add_option("--window", *window, "NCC window size (odd)")->capture_default_str();
  sub->add_option("--min-std", o->ncc.min_std, "grey-level std (DN) under which a window is flat")->capture_default_str();
  sub->add_option("--aggregation", *aggregation, "over the queries: mean | best-k")->capture_default_str();
  sub->add_option("--best-k", o->sweep.best_k, "k of best-k")->capture_default_str();
  sub->add_option("--grid-step", o->sweep.grid_step, "node spacing of interpolated warps (px)")->capture_default_str();
  sub->add_option("--paths", o->sgm.paths, "SGM paths: 8 or 16")->capture_default_str();
  sub->add_option("--p1", o->sgm.p1, "SGM P1, cost units (cost in [0, 1])")->capture_default_str();
  sub->add_option("--p2", o->sgm.p2, "SGM P2, cost units")->capture_default_str();
  sub->add_option("--adaptive-p2", o->sgm.adaptive_p2, "reduce P2 across grey-level edges (true/false)")->capture_default_str();
  sub->add_option("--p2-gamma", o->sgm.p2_gamma, "grey-level difference that halves P2")->capture_default_str();
  sub->add_option("--uniqueness", o->sgm.uniqueness, "reject when best > (1 - u) second best (0 = off)")->capture_default_str();
  sub->add_option("--subpixel", o->sgm.subpixel, "parabola refinement (true/false)")->capture_default_str();
  sub->add_option("--levels", o->pyramid.levels, "pyramid levels (1 = full range at full resolution)")->capture_default_str();
  sub->add_option("--min-side", o->pyramid.min_side, "fewer levels if the coarsest short side would be smaller")->capture_default_str();
  sub->add_option("--envelope-steps", o->pyramid.envelope_steps, "a: envelope dilation, hypothesis steps")->capture_default_str();
  sub->add_option("--envelope-radius", o->pyramid.envelope_radius, "p: envelope neighbourhood radius, coarse pixels")->capture_default_str();
}

void AddSimilarityFlags(CLI::App* sub, std::string* similarity, std::string* model, int* learned_from) {
  sub->add_option("--similarity", *similarity, "ncc | cosine | mlp (learned: needs --model)")->capture_default_str();
  sub->add_option("--model", *model, "model.json of a learned similarity (tools/models/convert_torchscript.py)");
  sub->add_option("--learned-from-level", *learned_from, "learned similarity from level 1/N on (coarser: NCC)")->capture_default_str();
}

std::pair<double, double> ParseMinMax(const std::string& s, const std::string& flag) {
  const size_t comma = s.find(',');
  try {
    DIMKIT_REQUIRE(comma != std::string::npos, "");
    size_t a = 0, b = 0;
    const double x = std::stod(s.substr(0, comma), &a), y = std::stod(s.substr(comma + 1), &b);
    DIMKIT_REQUIRE(a == comma && b == s.size() - comma - 1, "");
    return {x, y};
  } catch (const std::exception&) {
    throw InputError(StrCat(flag, ": expected MIN,MAX, got '", s, "'"));
  }
}

std::vector<int> ParseInts(const std::string& s, size_t count, const std::string& flag, const char* form) {
  std::vector<int> v;
  std::string rest = s;
  for (size_t start = 0; start <= rest.size();) {
    const size_t comma = std::min(rest.find(',', start), rest.size());
    const std::string item = rest.substr(start, comma - start);
    int x = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), x);
    DIMKIT_REQUIRE(!item.empty() && ec == std::errc() && end == item.data() + item.size(), flag, ": expected ", form,
                   " (integers), got '", s, "'");
    v.push_back(x);
    start = comma + 1;
  }
  DIMKIT_REQUIRE(v.size() == count, flag, ": expected ", form, " (", count, " integers), got '", s, "'");
  return v;
}

void FinishMatcherOptions(matching::MatchOptions* o, const std::string& aggregation, int window) {
  DIMKIT_REQUIRE(window % 2 == 1, "--window: expected an odd size, got ", window);
  o->ncc.radius = window / 2;
  o->sweep.aggregation = matching::ParseAggregation(aggregation);
  o->Check();
}

int64_t TotalRamBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? int64_t(pages) * size : int64_t(8) << 30;
}

void CheckMemory(int64_t estimate, double max_memory_gb, const std::string& what) {
  DIMKIT_REQUIRE(max_memory_gb >= 0, "--max-memory: expected GB >= 0, got ", max_memory_gb);
  const int64_t limit = max_memory_gb > 0 ? int64_t(max_memory_gb * 1e9) : TotalRamBytes() * 8 / 10;
  DIMKIT_REQUIRE(estimate <= limit, what, " needs about ", std::fixed, std::setprecision(2),
                 estimate / 1e9, " GB, more than --max-memory ", limit / 1e9,
                 " GB: use fewer views, a narrower --depth-range, more --levels, or raise --max-memory");
}

matching::LevelCallback LevelPrinter(std::ostream* err, const std::string& command) {
  if (!Progress::DefaultEnabled()) return nullptr;
  return [err, command](int level, int levels, const matching::LevelReport& r) {
    *err << command << ": level " << level + 1 << "/" << levels << " (1/" << r.scale << ", "
         << r.width << "x" << r.height << ", " << r.hypotheses << " hypotheses, "
         << std::fixed << std::setprecision(1) << r.mean_envelope << " per pixel): "
         << std::setprecision(2) << r.seconds << " s, " << 100.0 * r.valid / (double(r.width) * r.height)
         << " % valid\n";
  };
}

nlohmann::json LevelsJson(const matching::MatchResult& r) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& l : r.levels) j.push_back(l.ToJson());
  return j;
}

std::optional<matching::LearnedSetup> LoadSimilarity(const std::string& similarity,
                                                     const std::string& model, int learned_from_scale,
                                                     const matching::NccOptions& ncc,
                                                     double* feature_seconds, nlohmann::json* model_json) {
  DIMKIT_REQUIRE(similarity == "ncc" || similarity == "cosine" || similarity == "mlp",
                 "--similarity: expected ncc, cosine or mlp, got '", similarity, "'");
  *model_json = nullptr;
  if (similarity == "ncc") return std::nullopt;
  DIMKIT_REQUIRE(!model.empty(), "--similarity ", similarity,
                 " needs --model model.json (see docs/matching.md: converting the published MS-AFF)");
  DIMKIT_REQUIRE(std::filesystem::exists(model), "--model ", model, ": no such file");
  DIMKIT_REQUIRE(learned_from_scale >= 1 && (learned_from_scale & (learned_from_scale - 1)) == 0,
                 "--learned-from-level: expected a power of two (1, 2, 4, ...), got ", learned_from_scale);
  const nlohmann::json j = io::ReadJsonFile(model);
  const matching::ModelSpec spec = matching::ModelSpec::FromJson(j, model);
  DIMKIT_REQUIRE(j.contains("features") && j["features"].is_string(), model,
                 ": field 'features': expected the feature network's ONNX file name");
  const std::string features = io::ResolvePath(model, j["features"].get<std::string>());
  DIMKIT_REQUIRE(std::filesystem::exists(features), features, ": no such file (model.json 'features' of ", model, ")");
  matching::LearnedSetup setup;
  setup.features = std::make_shared<matching::FeatureNetwork>(spec, io::ReadTextFile(features), features);
  setup.kind = similarity == "mlp" ? matching::LearnedKind::kMlp : matching::LearnedKind::kCosine;
  std::string mlp_path;
  if (setup.kind == matching::LearnedKind::kMlp) {
    DIMKIT_REQUIRE(spec.has_mlp && j["mlp"].is_string(), model,
                   ": --similarity mlp needs the field 'mlp' (the decision network's ONNX file)");
    mlp_path = io::ResolvePath(model, j["mlp"].get<std::string>());
    DIMKIT_REQUIRE(std::filesystem::exists(mlp_path), mlp_path, ": no such file (model.json 'mlp' of ", model, ")");
    setup.mlp = std::make_shared<matching::DecisionMlp>(io::ReadTextFile(mlp_path), spec.feature_dim, mlp_path);
  }
  setup.learned_from_scale = learned_from_scale;
  setup.ncc = ncc;
  setup.progress = Progress::DefaultEnabled();
  setup.seconds = feature_seconds;
  *model_json = {{"model", std::filesystem::absolute(model).string()}, {"name", spec.name},
                 {"features", features}, {"mlp", mlp_path}, {"feature_dim", spec.feature_dim},
                 {"tile", spec.tile}, {"overlap", spec.overlap},
                 {"learned_from_level", learned_from_scale}};
  return setup;
}


namespace {
// The world box of the scene's Lidar (robust z percentiles: header bounds hold the outliers).
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> LidarBox(const Scene& scene) {
  if (scene.lidar.empty()) return std::nullopt;
  for (const std::string& path : scene.lidar)
    DIMKIT_REQUIRE(fs::exists(path), path, ": no such file (listed in the scene's 'lidar')");
  auto stream = io::OpenPointStreams(scene.lidar);
  return matching::RobustCloudBox(stream.get());
}
}  // namespace

MatchInputs PrepareMatch(const std::string& scene_path, const std::string& ref_id, const std::string& views,
                         const std::string& depth_range, const matching::ViewSelectionOptions& selection) {
  MatchInputs m;
  m.scene = io::ReadScene(scene_path);
  const Scene& scene = m.scene;
  m.ref = scene.FindImage(ref_id);
  const int ref = m.ref;
  DIMKIT_REQUIRE(ref >= 0, "--ref: '", ref_id, "' is not an image of ", scene_path);
  // Every camera, and every image's size against its camera, before any heavy work.
  std::vector<std::unique_ptr<Camera>>& cams = m.cams;
  for (const SceneImage& im : scene.images) {
    DIMKIT_REQUIRE(fs::exists(im.image_path), im.image_path, ": no such file (image '", im.id,
                   "' of ", scene_path, ")");
    cams.push_back(io::ReadImageCamera(im, scene.crs));
  }
  const Camera& ref_cam = *cams[ref];

  // The range of values to search.
  std::pair<double, double>& range = m.range;
  std::string& range_source = m.range_source;
  std::optional<std::vector<int>> explicit_views;
  if (!views.empty()) {
    explicit_views.emplace();
    for (const std::string& id : SplitIds(views)) {
      const int i = scene.FindImage(id);
      DIMKIT_REQUIRE(i >= 0, "--views: '", id, "' is not an image of ", scene_path);
      DIMKIT_REQUIRE(i != ref, "--views: '", id, "' is the reference itself");
      explicit_views->push_back(i);
    }
    DIMKIT_REQUIRE(!explicit_views->empty(), "--views: no image id given");
  }
  if (!depth_range.empty()) {
    range = ParseMinMax(depth_range, "--depth-range");
    range_source = "--depth-range";
  } else if (auto box = LidarBox(scene); box && matching::ValueRangeFromBox(ref_cam, box->first, box->second)) {
    range = *matching::ValueRangeFromBox(ref_cam, box->first, box->second);
    range_source = "lidar z percentiles 0.1-99.9";
  } else {
    // Sparse SIFT matches with the explicit views, else with up to 4 other images.
    std::vector<int> with = explicit_views ? *explicit_views : std::vector<int>{};
    for (size_t i = 0; !explicit_views && i < scene.images.size() && with.size() < 4; ++i)
      if (int(i) != ref) with.push_back(int(i));
    DIMKIT_REQUIRE(!with.empty(), scene_path, ": the scene has no image besides the reference");
    const Image8 ref8 = io::ReadGrey8(scene.images[ref].image_path);
    std::vector<Image8> imgs;
    for (int i : with) imgs.push_back(io::ReadGrey8(scene.images[i].image_path));
    std::vector<matching::MatchView> mv;
    for (size_t k = 0; k < with.size(); ++k) mv.push_back({&imgs[k], cams[with[k]].get()});
    int n = 0;
    range = matching::ValueRangeFromMatches({&ref8, &ref_cam}, mv,
                                            StrCat("reference ", ref_id, " (no Lidar, no --depth-range)"), &n);
    range_source = StrCat("sift (", n, " matches with ", with.size(), " images)");
  }
  DIMKIT_REQUIRE(range.first < range.second, "--depth-range: empty or inverted range [",
                 range.first, ", ", range.second, "]");
  if (!ref_cam.ValueIsHeight())
    DIMKIT_REQUIRE(range.first > 0, "--depth-range: depths must be > 0, got [", range.first, ", ",
                   range.second, "]");

  // The queries.
  m.mid = ref_cam.ValueIsHeight() ? 0.5 * (range.first + range.second)
                                             : 2.0 / (1.0 / range.first + 1.0 / range.second);
  std::vector<const Camera*> others;
  std::vector<int> other_index;
  for (size_t i = 0; i < scene.images.size(); ++i)
    if (int(i) != ref && (!explicit_views || std::count(explicit_views->begin(), explicit_views->end(), int(i)))) {
      others.push_back(cams[i].get());
      other_index.push_back(int(i));
    }
  matching::ViewSelectionOptions sel = selection;
  if (explicit_views) {
    // Given views are all used, whatever their B/H; they must still overlap.
    sel.count = static_cast<int>(others.size());
    sel.min_base_to_height = 0;
    sel.max_base_to_height = 1e9;
  }
  std::vector<matching::ViewCandidate> ranked = matching::ChooseViews(ref_cam, others, m.mid, sel);
  std::vector<int>& chosen = m.chosen;
  json& views_json = m.views_json;
  views_json = json::array();
  for (const auto& c : ranked) {
    views_json.push_back(c.ToJson(scene.images[other_index[c.index]].id));
    if (c.chosen) chosen.push_back(other_index[c.index]);
    else if (explicit_views)
      throw InputError(StrCat("--views: '", scene.images[other_index[c.index]].id,
                              "' does not overlap the reference ", ref_id, " (", c.reason, ")"));
  }
  DIMKIT_REQUIRE(!chosen.empty(), "no query overlaps the reference ", ref_id, " within the B/H window [",
                 sel.min_base_to_height, ", ", sel.max_base_to_height, "] and overlap >= ",
                 sel.min_overlap, ": give --views or widen --bh");
  return m;
}

}  // namespace dimkit::apps
