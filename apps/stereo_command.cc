// dimkit stereo --left L --right R --out DISP.tif --disparities MIN,MAX
#include <chrono>
#include <cmath>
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
#include "matching/pyramid.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct StereoArgs {
  std::string left, right, out, disparities, confidence, sidecar, similarity = "ncc",
      aggregation = "mean";
  int window = 5;
  int learned_from = 4;
  std::string model;
  double max_memory_gb = 0;
  matching::MatchOptions options;
};

void RunStereo(StereoArgs& a, std::ostream& out, std::ostream& err) {
  const auto t0 = std::chrono::steady_clock::now();
  FinishMatcherOptions(&a.options, a.aggregation, a.window);
  double feature_seconds = 0;
  json model_json;
  const auto learned =
      LoadSimilarity(a.similarity, a.model, a.learned_from, a.options.ncc, &feature_seconds, &model_json);
  const matching::SimilarityFactory factory = learned ? matching::MakeLearnedFactory(*learned) : nullptr;
  const auto [lo, hi] = ParseMinMax(a.disparities, "--disparities");
  DIMKIT_REQUIRE(lo == std::floor(lo) && hi == std::floor(hi) && std::fabs(lo) < 1e6 && std::fabs(hi) < 1e6,
                 "--disparities: expected MIN,MAX integers, got '", a.disparities, "'");
  const int dmin = static_cast<int>(lo), dmax = static_cast<int>(hi);
  DIMKIT_REQUIRE(dmin <= dmax, "--disparities: empty or inverted range ", dmin, ",", dmax);
  const std::string ext = fs::path(a.out).extension().string();
  DIMKIT_REQUIRE(ext == ".tif" || ext == ".tiff" || ext == ".pfm", "--out ", a.out,
                 ": expected a .tif or .pfm file name");
  for (const std::string* p : {&a.left, &a.right}) DIMKIT_REQUIRE(fs::exists(*p), *p, ": no such file");
  const io::RasterInfo li = io::ReadRasterInfo(a.left), ri = io::ReadRasterInfo(a.right);
  DIMKIT_REQUIRE(li.width == ri.width && li.height == ri.height, "left ", a.left, " is ", li.width,
                 "x", li.height, " but right ", a.right, " is ", ri.width, "x", ri.height,
                 ": a rectified pair has one size");
  CheckMemory(matching::EstimateMatchBytes(li.width, li.height, 1, dmax - dmin + 1, a.options),
              a.max_memory_gb, "this pair");
  const RasterF left = io::ReadGreyAs8Bit(a.left), right = io::ReadGreyAs8Bit(a.right);
  const matching::MatchResult r = matching::MatchStereo(left, right, dmin, dmax, a.options, factory,
                                                        LevelPrinter(&err, "stereo"),
                                                        Progress::DefaultEnabled());
  io::WriteFloatRaster(a.out, r.value);
  if (!a.confidence.empty()) io::WriteFloatRaster(a.confidence, r.confidence);
  int64_t valid = 0;
  for (float v : r.value.Vector()) valid += IsValid(v);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json j = {{"dimkit", "stereo"}, {"version", "0.1.0"},
            {"left", fs::absolute(a.left).string()}, {"right", fs::absolute(a.right).string()},
            {"output", fs::absolute(a.out).string()}, {"similarity", a.similarity},
            {"model", model_json}, {"feature_seconds", feature_seconds},
            {"disparities", {dmin, dmax}}, {"options", a.options.ToJson()},
            {"levels", LevelsJson(r)}, {"valid_pixels", valid},
            {"pixels", int64_t(left.Width()) * left.Height()}, {"seconds", seconds},
            {"inputs", {{"left", HashFile(a.left)}, {"right", HashFile(a.right)}}}};
  if (!a.confidence.empty()) j["confidence"] = fs::absolute(a.confidence).string();
  io::WriteJsonFile(a.sidecar.empty() ? fs::path(a.out).replace_extension(".json").string() : a.sidecar, j);
  out << "stereo: " << left.Width() << "x" << left.Height() << ", disparities " << dmin << ".."
      << dmax << ", " << std::fixed << std::setprecision(1)
      << 100.0 * valid / (double(left.Width()) * left.Height()) << " % valid, "
      << std::setprecision(2) << seconds << " s -> " << a.out << "\n";
}

}  // namespace

void SetupStereo(CLI::App* sub, std::ostream* out, std::ostream* err) {
  auto a = std::make_shared<StereoArgs>();
  sub->add_option("--left", a->left, "left image of a rectified pair (any GDAL format: PNG, PPM, PGM, TIFF)")->required();
  sub->add_option("--right", a->right, "right image, same size")->required();
  sub->add_option("--out", a->out, "left-image disparities, float32 .tif or .pfm, NaN = none")->required();
  sub->add_option("--disparities", a->disparities, "MIN,MAX: left (u, v) matches right (u - d, v)")->required();
  AddSimilarityFlags(sub, &a->similarity, &a->model, &a->learned_from);
  sub->add_option("--confidence", a->confidence, "also write the SGM confidence raster here");
  sub->add_option("--sidecar", a->sidecar, "JSON sidecar (default: --out with .json)");
  sub->add_option("--lr-tolerance", a->options.lr_tolerance, "left-right check, pixels (< 0 = off)")->capture_default_str();
  sub->add_flag("--fill-holes", a->options.fill_holes, "fill rejected pixels from the background side");
  sub->add_option("--max-memory", a->max_memory_gb, "GB; refuse a pair estimated above (0 = 80 % of RAM)")->capture_default_str();
  AddMatcherFlags(sub, &a->options, &a->aggregation, &a->window);
  sub->footer(
      "Example:\n"
      "  dimkit stereo --left im2.ppm --right im6.ppm --disparities 0,31 --out disp.tif\n"
      "  dimkit eval --pred disp.tif --gt disp2.pgm --gt-scale 8 --zero-invalid --gsd 1 --threshold 1000");
  sub->callback([a, out, err] { RunStereo(*a, *out, *err); });
}

}  // namespace dimkit::apps
