#include "pipelines/fuse.h"

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"
#include "pipelines/scene_files.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

void FuseOptions::Check() const {
  options.Check();
  fuse.Check();
  plan.Check();
  similarity.Check();
  radiometry.Check();
  CheckRasterOutput(out);
}

json FuseOptions::ToJson() const {
  return {{"scene", scene}, {"ref", ref}, {"out", out}, {"pairs_dir", pairs_dir}, {"sidecar", sidecar},
          {"similarity", matching::ToString(similarity.kind)}, {"model", similarity.model},
          {"options", options.ToJson()}, {"tolerance", fuse.tolerance}, {"min_agree", fuse.min_agree},
          {"num_views", plan.selection.count}, {"views", plan.views}, {"dem", dem}, {"dem_geoid", dem_geoid}};
}

std::string FuseResult::Brief() const {
  std::ostringstream s;
  s << "fuse " << ref << ": " << pairs << " pairs, " << std::fixed << std::setprecision(1) << fused_percent
    << " % fused, " << disagreed_percent << " % without agreement, " << std::setprecision(2) << seconds << " s -> "
    << out << "\n";
  return s.str();
}

FuseResult RunFuse(const FuseOptions& a, const Log& log) {
  const auto t0 = std::chrono::steady_clock::now();
  a.options.Check();
  a.fuse.Check();
  CheckRasterOutput(a.out);
  json model_json;
  std::optional<matching::LearnedSetup> learned = LoadSimilarity(a.similarity, a.options.ncc, &model_json);
  const SceneFiles files(a.scene, a.radiometry, a.dem, a.dem_geoid);
  const Scene& scene = files.scene();
  {
    NamedPaths inputs = SceneInputs(scene, a.scene);
    inputs.insert(inputs.end(), {{"--model", a.similarity.model}, {"--dem", a.dem}, {"--dem-geoid", a.dem_geoid}});
    CheckOutputPaths(inputs, {{"--out", a.out}, {"--sidecar", io::SidecarPath(a.out, a.sidecar)}});
  }
  const matching::MatchPlan plan = matching::PlanMatch(scene, files.cameras(), a.ref, a.plan,
                                                       /*learned=*/false, /*sweep=*/nullptr, files);
  const Camera& ref_cam = *plan.ref_camera;
  DIMKIT_REQUIRE(!ref_cam.ValueIsHeight(), "fuse: reference '", a.ref,
                 "' is an RPC image; late fusion rectifies pinhole pairs only (use dimkit match)");
  for (size_t k = 0; k < plan.queries.size(); ++k)
    DIMKIT_REQUIRE(!plan.query_cameras[k]->ValueIsHeight(), "fuse: query '", plan.query_ids[k],
                   "' is an RPC image; late fusion rectifies pinhole pairs only");
  // One factory for every pair: its caches know images by what they are (the pair's name).
  std::shared_ptr<const matching::LearnedStats> learned_stats;
  const matching::SimilarityFactory factory = MakeFactory(learned, &learned_stats);
  Mask ref_valid;
  const RasterF ref_img = files.Grey(plan.ref, &ref_valid);
  // Outputs, written together or not at all (fused depth, sidecar, the pairs' depths).
  io::OutputSet outputs;
  std::vector<DepthMap> maps;
  int64_t nodata_taken = 0;  // summed over the pairs
  json pairs = json::array();
  for (size_t k = 0; k < plan.queries.size(); ++k) {
    const std::string& id = plan.query_ids[k];
    const std::string pair = a.ref + "-" + id;
    const RasterF q = files.Grey(plan.queries[k]);
    const auto tp = std::chrono::steady_clock::now();
    matching::PairDepthInfo info;
    maps.push_back(matching::PairwiseDepth({&ref_img, &ref_cam}, {&q, plan.query_cameras[k]}, plan.range.min,
                                           plan.range.max, a.options, factory, pair, &info));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tp).count();
    const int64_t taken = MaskNodata(ref_valid, &maps.back());  // no depth where the reference has no data
    info.valid -= taken;
    nodata_taken += taken;
    json pj = info.ToJson();
    pj["query"] = id;
    pj["seconds"] = s;
    pj["reference_nodata_removed"] = taken;
    if (!a.pairs_dir.empty()) {
      const std::string f = (fs::path(a.pairs_dir) / (pair + ".tif")).string();
      io::WriteFloatRaster(outputs.File(f), maps.back());
      pj["depth"] = fs::absolute(f).string();
    }
    pairs.push_back(pj);
    log.Err() << "fuse " << pair << ": disparities " << info.dmin << "-" << info.dmax << ", " << std::fixed
        << std::setprecision(1) << 100.0 * info.valid / (double(ref_cam.Width()) * ref_cam.Height())
        << " % of the reference, " << s << " s\n";
  }
  std::vector<const DepthMap*> ptrs;
  for (const auto& m : maps) ptrs.push_back(&m);
  matching::FuseStats st;
  RasterF fused = matching::FuseDepths(ptrs, a.fuse, &st);
  fused.SetGeo(io::ReadRasterInfo(scene.images[size_t(plan.ref)].image_path).geo);
  io::WriteFloatRaster(outputs.File(a.out), fused);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double pixels = double(fused.Width()) * fused.Height();
  json j = io::SidecarHeader("fuse");
  j.update({{"scene", fs::absolute(a.scene).string()},
            {"reference", a.ref}, {"value", "depth"}, {"output", fs::absolute(a.out).string()},
            {"similarity", matching::ToString(a.similarity.kind)}, {"model", model_json},
            {"feature_seconds", learned_stats->feature_seconds}, {"queries", plan.query_ids},
            {"view_candidates", plan.view_candidates},
            {"range", {{"min", plan.range.min}, {"max", plan.range.max}, {"source", plan.range.source}}},
            {"fusion", {{"tolerance", a.fuse.tolerance}, {"min_agree", a.fuse.min_agree}, {"fused", st.fused},
                        {"disagreed", st.disagreed}, {"unseen", st.unseen}}},
            {"pairs", pairs}, {"options", a.options.ToJson()}, {"valid_pixels", st.fused},
            {"pixels", int64_t(pixels)}, {"reference_nodata_removed", nodata_taken}, {"radiometry", files.RadiometryJson()}, {"seconds", seconds}, {"inputs", {{"scene", io::HashFile(a.scene)}}}});
  const std::string sidecar = io::SidecarPath(a.out, a.sidecar);
  io::WriteSidecar(outputs.File(sidecar), j);
  outputs.Commit();
  FuseResult res;
  res.out = a.out;
  res.sidecar = sidecar;
  res.ref = a.ref;
  res.pairs = plan.queries.size();
  res.fused_percent = 100.0 * st.fused / pixels;
  res.disagreed_percent = 100.0 * st.disagreed / pixels;
  res.seconds = seconds;
  res.sidecar_json = std::move(j);
  return res;
}

}  // namespace dimkit::pipelines
