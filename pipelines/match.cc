#include "pipelines/match.h"

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"
#include "pipelines/scene_files.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The queries' own depth maps for the consistency step (<dir>/<id>.tif), each checked against
// its camera before any work.
std::vector<std::string> ConsistencyFiles(const std::string& dir, const matching::MatchPlan& plan) {
  std::vector<std::string> files;
  for (size_t k = 0; k < plan.queries.size(); ++k) {
    const std::string& id = plan.query_ids[k];
    const Camera& cam = *plan.query_cameras[k];
    const std::string f = (fs::path(dir) / (id + ".tif")).string();
    DIMKIT_REQUIRE(fs::exists(f), "--consistency: ", f, " is missing (the depth map of query '", id,
                   "', from dimkit match --ref ", id, ")");
    const io::RasterInfo info = io::ReadRasterInfo(f);
    DIMKIT_REQUIRE(info.width == cam.Width() && info.height == cam.Height(), f, " is ", info.width, "x",
                   info.height, " but image '", id, "' is ", cam.Width(), "x", cam.Height());
    files.push_back(f);
  }
  return files;
}

}  // namespace

void MatchOptions::Check() const {
  DIMKIT_REQUIRE(!scene.empty() && !ref.empty() && !out.empty(), "match: SCENE, --ref and --out are required");
  options.Check();
  plan.Check();
  similarity.Check();
  radiometry.Check();
  CheckRasterOutput(out);
}

json MatchOptions::ToJson() const {
  return {{"scene", scene}, {"ref", ref}, {"out", out}, {"confidence", confidence}, {"sidecar", sidecar},
          {"consistency_dir", consistency_dir}, {"similarity", matching::ToString(similarity.kind)},
          {"model", similarity.model}, {"options", options.ToJson()}, {"dem", dem}, {"dem_geoid", dem_geoid},
          {"num_views", plan.selection.count}, {"views", plan.views}};
}

std::string MatchResult::Brief() const {
  std::ostringstream s;
  s << "match " << ref << ": " << queries << " queries, " << (height ? "height" : "depth") << " " << range_min << "-"
    << range_max << " m (" << range_source << "), " << hypotheses << " hypotheses, " << std::fixed
    << std::setprecision(1) << valid_percent << " % valid, " << std::setprecision(2) << seconds << " s -> " << out
    << "\n";
  return s.str();
}

MatchResult RunMatch(const MatchOptions& a, const Log& log) {
  const auto t_start = std::chrono::steady_clock::now();
  a.options.Check();
  json model_json;
  std::optional<matching::LearnedSetup> learned = LoadSimilarity(a.similarity, a.options.ncc, &model_json);
  CheckRasterOutput(a.out);

  const SceneFiles files(a.scene, a.radiometry, a.dem, a.dem_geoid);
  const Scene& scene = files.scene();
  const std::string sidecar = io::SidecarPath(a.out, a.sidecar);
  {
    NamedPaths inputs = SceneInputs(scene, a.scene);
    inputs.insert(inputs.end(), {{"--model", a.similarity.model}, {"--dem", a.dem}, {"--dem-geoid", a.dem_geoid}});
    CheckOutputPaths(inputs, {{"--out", a.out}, {"--confidence", a.confidence}, {"--sidecar", sidecar}});
  }
  const matching::MatchPlan plan =
      matching::PlanMatch(scene, files.cameras(), a.ref, a.plan, learned.has_value(), &a.options, files);
  for (const std::string& note : plan.notes) log.Err() << "dimkit match: note: " << note << "\n";
  const std::vector<std::string> consistency_files =
      a.consistency_dir.empty() ? std::vector<std::string>{} : ConsistencyFiles(a.consistency_dir, plan);
  if (learned) learned->priors = plan.priors;
  std::shared_ptr<const matching::LearnedStats> learned_stats;
  const matching::SimilarityFactory factory = MakeFactory(learned, &learned_stats);
  a.memory.Check(plan.EstimateBytes(a.options), StrCat("matching ", a.ref, " with ", plan.queries.size(), " queries"));

  // The work.
  const std::string& ref_path = scene.images[size_t(plan.ref)].image_path;
  Mask ref_valid;
  const RasterF ref8 = plan.tile ? files.Grey(plan.ref, plan.tile->rx0, plan.tile->ry0, plan.tile->rw, plan.tile->rh,
                                              &ref_valid)
                                 : files.Grey(plan.ref, &ref_valid);
  std::vector<RasterF> queries;
  for (int i : plan.queries) queries.push_back(files.Grey(i));
  std::vector<DepthMap> query_values;
  for (const std::string& f : consistency_files) query_values.push_back(io::ReadFloatRaster(f));
  matching::MatchRunResult r =
      matching::RunMatchPlan(plan, ref8, queries, a.options, factory, consistency_files.empty() ? nullptr : &query_values,
                             LevelPrinter(log.ErrStream(), "match"), Progress::DefaultEnabled());

  // Outputs, written together or not at all (depth, confidence, sidecar).
  io::OutputSet outputs;
  RasterF& value = r.match.value;
  const int64_t nodata_taken = MaskNodata(ref_valid, &value, &r.match.confidence);
  r.valid -= nodata_taken;
  std::optional<GeoReference> geo = io::ReadRasterInfo(ref_path).geo;
  if (geo && plan.tile) geo = geo->Shifted(plan.tile->rx0, plan.tile->ry0);  // the region's origin
  value.SetGeo(geo);
  io::WriteFloatRaster(outputs.File(a.out), value);
  if (!a.confidence.empty()) io::WriteFloatRaster(outputs.File(a.confidence), r.match.confidence);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  json j = plan.ToJson();
  j.update(r.ToJson());
  j.update(io::SidecarHeader("match"));
  j.update({{"scene", fs::absolute(a.scene).string()},
            {"output", fs::absolute(a.out).string()}, {"similarity", matching::ToString(a.similarity.kind)},
            {"model", model_json}, {"feature_seconds", learned_stats->feature_seconds},
            {"aggregation", matching::ToString(a.options.sweep.aggregation)}, {"options", a.options.ToJson()},
            {"view_selection", {{"num_views", a.plan.selection.count},
                                {"bh", {a.plan.selection.min_base_to_height, a.plan.selection.max_base_to_height}},
                                {"min_overlap", a.plan.selection.min_overlap}}},
            {"radiometry", files.RadiometryJson()}, {"seconds", seconds}, {"inputs", {{"scene", io::HashFile(a.scene)}}}});
  if (!a.confidence.empty()) j["confidence"] = fs::absolute(a.confidence).string();
  j["reference_nodata_removed"] = nodata_taken;
  if (plan.tile) j["tile_margin"] = a.plan.tile_margin;
  if (!j["consistency"].is_null()) j["consistency"]["dir"] = fs::absolute(a.consistency_dir).string();
  io::WriteSidecar(outputs.File(sidecar), j);
  outputs.Commit();
  MatchResult res;
  res.out = a.out;
  res.sidecar = sidecar;
  res.ref = a.ref;
  res.queries = plan.queries.size();
  res.height = plan.ValueIsHeight();
  res.range_min = plan.range.min, res.range_max = plan.range.max, res.range_source = plan.range.source;
  res.hypotheses = plan.finest.count;
  res.valid_percent = 100.0 * r.valid / (double(value.Width()) * value.Height());
  res.seconds = seconds;
  res.sidecar_json = std::move(j);
  return res;
}

}  // namespace dimkit::pipelines
