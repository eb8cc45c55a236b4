#include "apps/flag_util.h"

#include <algorithm>
#include <charconv>

#include <CLI/CLI.hpp>

#include "core/error.h"

namespace dimkit::apps {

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

std::vector<std::string> SplitIds(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string id; std::getline(in, id, ',');)
    if (!id.empty()) out.push_back(id);
  return out;
}

CLI::Option* AddMinMax(CLI::App* sub, const std::string& name, double* lo, double* hi, const std::string& help) {
  return sub
      ->add_option_function<std::string>(
          name, [name, lo, hi](const std::string& s) { std::tie(*lo, *hi) = ParseMinMax(s, name); }, help)
      ->type_name("MIN,MAX")
      ->default_str(DefaultText(*lo) + "," + DefaultText(*hi));
}

CLI::Option* AddOptionalMinMax(CLI::App* sub, const std::string& name,
                               std::optional<std::pair<double, double>>* range, const std::string& help) {
  return sub
      ->add_option_function<std::string>(
          name, [name, range](const std::string& s) { *range = ParseMinMax(s, name); }, help)
      ->type_name("MIN,MAX");
}

CLI::Option* AddIds(CLI::App* sub, const std::string& name, std::vector<std::string>* ids, const std::string& help) {
  return sub
      ->add_option_function<std::string>(
          name,
          [name, ids](const std::string& s) {
            *ids = SplitIds(s);
            DIMKIT_REQUIRE(!ids->empty(), name, ": no image id given");
          },
          help)
      ->type_name("ID,ID,...");
}

void AddRadiometryFlags(CLI::App* sub, RadiometryOptions* o) {
  sub->add_option_function<std::string>(
         "--radiometry",
         [o](const std::string& text) {
           const int band = o->band;  // --band may come first
           *o = ParseRadiometry(text);
           o->band = band;
         },
         "grey range of each image mapped onto 0-255: auto (8-bit as is; else NBITS, else the 0.1/99.9 % "
         "percentiles of its pixels), type (by data type: UInt16 / 65535) or range:MIN,MAX")
      ->default_str("auto");
  sub->add_option("--band", o->band, "band matched (1-based); 0: the panchromatic band, RGB luminance, else band 1")
      ->capture_default_str();
}

void AddDemFlags(CLI::App* sub, std::string* dem, std::string* geoid, double* margin) {
  sub->add_option("--dem", *dem, margin ? "DEM raster (SRTM-like, any CRS GDAL knows): the height range, DEM +- --dem-margin"
                                        : "DEM raster (SRTM-like): a prior on the tie points' heights (fixes the shift along the epipolar lines)");
  sub->add_option("--dem-geoid", *geoid, "geoid grid (e.g. EGM96 .gtx) when the DEM's heights are above a geoid (SRTM: yes)");
  if (margin) sub->add_option("--dem-margin", *margin, "metres around the DEM's heights")->capture_default_str();
}

namespace {

// An odd window size on the command line, a radius in the options (size = 2 r + 1).
void AddOddWindowFlag(CLI::App* sub, const std::string& name, int* radius, const std::string& help) {
  sub->add_option_function<int>(
         name,
         [name, radius](int w) {
           DIMKIT_REQUIRE(w > 0 && w % 2 == 1, name, ": expected an odd size, got ", w);
           *radius = w / 2;
         },
         help)
      ->type_name("INT")
      ->default_str(DefaultText(2 * *radius + 1));
}

}  // namespace

void AddMatcherFlags(CLI::App* sub, matching::MatchOptions* o) {
  AddOddWindowFlag(sub, "--window", &o->ncc.radius, "NCC window size (odd)");
  sub->add_option("--min-std", o->ncc.min_std, "grey-level std (DN) under which a window is flat")->capture_default_str();
  sub->add_option_function<std::string>(
         "--aggregation", [o](const std::string& s) { o->sweep.aggregation = matching::ParseAggregation(s); },
         "over the queries: mean | best-k")
      ->type_name("TEXT")
      ->default_str(matching::ToString(o->sweep.aggregation));
  sub->add_option("--best-k", o->sweep.best_k, "k of best-k")->capture_default_str();
  sub->add_option("--grid-step", o->sweep.grid_step, "node spacing of interpolated warps (px)")->capture_default_str();
  sub->add_option("--paths", o->sgm.paths, "SGM paths: 8 or 16")->capture_default_str();
  sub->add_option("--p1", o->sgm.p1, "SGM P1, cost units (cost in [0, 1])")->capture_default_str();
  sub->add_option("--p2", o->sgm.p2, "SGM P2, cost units")->capture_default_str();
  sub->add_option("--adaptive-p2", o->sgm.adaptive_p2, "reduce P2 across grey-level edges (true/false)")->capture_default_str();
  sub->add_option("--p2-gamma", o->sgm.p2_gamma, "grey-level difference (DN) that halves P2")->capture_default_str();
  AddOddWindowFlag(sub, "--learned-window", &o->learned_filter.radius,
                   "learned similarities: window averaging their costs before SGM (odd; 1 = off)");
  sub->add_option("--learned-window-gamma", o->learned_filter.gamma,
                  "grey-level difference (DN) that weighs a window neighbour 1/e (0 = plain mean)")
      ->capture_default_str();
  sub->add_option("--uniqueness", o->sgm.uniqueness, "reject when best > (1 - u) second best (0 = off)")->capture_default_str();
  sub->add_option("--subpixel", o->sgm.subpixel, "parabola refinement (true/false)")->capture_default_str();
  sub->add_option("--levels", o->pyramid.levels, "pyramid levels (1 = full range at full resolution)")->capture_default_str();
  sub->add_option("--min-side", o->pyramid.min_side, "fewer levels if the coarsest short side would be smaller (px)")->capture_default_str();
  sub->add_option("--envelope-steps", o->pyramid.envelope_steps, "a: envelope dilation, hypothesis steps")->capture_default_str();
  sub->add_option("--envelope-radius", o->pyramid.envelope_radius, "p: envelope neighbourhood radius, coarse pixels")->capture_default_str();
}

void AddSimilarityFlags(CLI::App* sub, matching::SimilarityOptions* o) {
  sub->add_option_function<std::string>(
         "--similarity", [o](const std::string& s) { o->kind = matching::ParseSimilarityKind(s); },
         "ncc | cosine | mlp (learned: needs --model)")
      ->type_name("TEXT")
      ->default_str(matching::ToString(o->kind));
  sub->add_option("--model", o->model, "model.json of a learned similarity (tools/models/convert_torchscript.py)");
  sub->add_option("--learned-from-scale", o->learned_from_scale,
                  "learned similarity from the pyramid level at scale 1/N on, N a power of two (coarser: NCC)")
      ->capture_default_str();
  // The flag's former name, kept for scripts written before it said what it holds.
  sub->add_option("--learned-from-level", o->learned_from_scale)->group("");
}

void AddViewSelectionFlags(CLI::App* sub, matching::ViewSelectionOptions* o) {
  sub->add_option("--num-views", o->count, "queries chosen automatically, at most")->capture_default_str();
  AddMinMax(sub, "--bh", &o->min_base_to_height, &o->max_base_to_height,
            "B/H window of automatic choice (2 tan(angle / 2) between the lines of sight)");
  sub->add_option("--min-overlap", o->min_overlap, "share of the reference a query must see")->capture_default_str();
}

}  // namespace dimkit::apps
