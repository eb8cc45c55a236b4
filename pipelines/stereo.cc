#include "pipelines/stereo.h"

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "io/atomic_file.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"
#include "pipelines/scene_files.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

void StereoOptions::Check() const {
  options.Check();
  similarity.Check();
  radiometry.Check();
  CheckRasterOutput(out);
}

json StereoOptions::ToJson() const {
  return {{"left", left}, {"right", right}, {"out", out}, {"confidence", confidence}, {"sidecar", sidecar},
          {"disparities", {disparities.first, disparities.second}},
          {"similarity", matching::ToString(similarity.kind)}, {"model", similarity.model},
          {"options", options.ToJson()}};
}

std::string StereoResult::Brief() const {
  std::ostringstream s;
  s << "stereo: " << width << "x" << height << ", disparities " << dmin << ".." << dmax << ", " << std::fixed
    << std::setprecision(1) << valid_percent << " % valid, " << std::setprecision(2) << seconds << " s -> " << out
    << "\n";
  return s.str();
}

StereoResult RunStereo(const StereoOptions& a, const Log& log) {
  const auto t0 = std::chrono::steady_clock::now();
  a.options.Check();
  json model_json;
  const auto learned = LoadSimilarity(a.similarity, a.options.ncc, &model_json);
  std::shared_ptr<const matching::LearnedStats> learned_stats;
  const matching::SimilarityFactory factory = MakeFactory(learned, &learned_stats);
  const auto [dmin, dmax] = a.disparities;
  CheckRasterOutput(a.out);
  for (const std::string* p : {&a.left, &a.right}) DIMKIT_REQUIRE(fs::exists(*p), *p, ": no such file");
  const std::string sidecar = io::SidecarPath(a.out, a.sidecar);
  CheckOutputPaths({{"--left", a.left}, {"--right", a.right}, {"--model", a.similarity.model}},
                   {{"--out", a.out}, {"--confidence", a.confidence}, {"--sidecar", sidecar}});
  const io::RasterInfo li = io::ReadRasterInfo(a.left), ri = io::ReadRasterInfo(a.right);
  DIMKIT_REQUIRE(li.width == ri.width && li.height == ri.height, "left ", a.left, " is ", li.width,
                 "x", li.height, " but right ", a.right, " is ", ri.width, "x", ri.height,
                 ": a rectified pair has one size");
  a.memory.Check(matching::EstimateMatchBytes(li.width, li.height, 1, dmax - dmin + 1, a.options), "this pair");
  io::GreyImages grey(a.radiometry);
  Mask left_valid;
  const RasterF left = grey.Read(a.left, "left", &left_valid), right = grey.Read(a.right, "right");
  matching::MatchResult r = matching::MatchStereo(left, right, dmin, dmax, a.options, factory,
                                                  LevelPrinter(log.ErrStream(), "stereo"), Progress::DefaultEnabled());
  const int64_t nodata_taken = MaskNodata(left_valid, &r.value, &r.confidence);
  // Outputs, written together or not at all (disparity, confidence, sidecar).
  io::OutputSet outputs;
  io::WriteFloatRaster(outputs.File(a.out), r.value);
  if (!a.confidence.empty()) io::WriteFloatRaster(outputs.File(a.confidence), r.confidence);
  int64_t valid = 0;
  for (float v : r.value.Vector()) valid += IsValid(v);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json j = io::SidecarHeader("stereo");
  j.update({{"left", fs::absolute(a.left).string()}, {"right", fs::absolute(a.right).string()},
            {"output", fs::absolute(a.out).string()}, {"similarity", matching::ToString(a.similarity.kind)},
            {"model", model_json}, {"feature_seconds", learned_stats->feature_seconds},
            {"disparities", {dmin, dmax}}, {"options", a.options.ToJson()},
            {"levels", LevelsJson(r)}, {"valid_pixels", valid},
            {"pixels", int64_t(left.Width()) * left.Height()}, {"radiometry", grey.Json()}, {"seconds", seconds},
            {"inputs", {{"left", io::HashFile(a.left)}, {"right", io::HashFile(a.right)}}}});
  if (!a.confidence.empty()) j["confidence"] = fs::absolute(a.confidence).string();
  j["reference_nodata_removed"] = nodata_taken;
  io::WriteSidecar(outputs.File(sidecar), j);
  outputs.Commit();
  StereoResult res;
  res.out = a.out;
  res.sidecar = sidecar;
  res.width = left.Width(), res.height = left.Height(), res.dmin = dmin, res.dmax = dmax;
  res.valid_percent = 100.0 * valid / (double(left.Width()) * left.Height());
  res.seconds = seconds;
  res.sidecar_json = std::move(j);
  return res;
}

}  // namespace dimkit::pipelines
