// dimkit fuse SCENE.json --ref ID --out DEPTH.tif: read, plan the queries and range
// (matching/plan.h), a two-view depth map of the reference with each query, fused, write.
#include <chrono>
#include <filesystem>
#include <iomanip>

#include "apps/args.h"
#include "apps/path_checks.h"
#include "apps/match_common.h"
#include "core/error.h"
#include "core/version.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "matching/fusion.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

void RunFuse(const FuseArgs& a, std::ostream& out, std::ostream& err) {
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
    CheckOutputPaths(inputs, {{"--out", a.out}, {"--sidecar", SidecarPath(a.out, a.sidecar)}});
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
    err << "fuse " << pair << ": disparities " << info.dmin << "-" << info.dmax << ", " << std::fixed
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
  json j = {{"dimkit", "fuse"}, {"version", Version()}, {"scene", fs::absolute(a.scene).string()},
            {"reference", a.ref}, {"value", "depth"}, {"output", fs::absolute(a.out).string()},
            {"similarity", matching::ToString(a.similarity.kind)}, {"model", model_json},
            {"feature_seconds", learned_stats->feature_seconds}, {"queries", plan.query_ids},
            {"view_candidates", plan.view_candidates},
            {"range", {{"min", plan.range.min}, {"max", plan.range.max}, {"source", plan.range.source}}},
            {"fusion", {{"tolerance", a.fuse.tolerance}, {"min_agree", a.fuse.min_agree}, {"fused", st.fused},
                        {"disagreed", st.disagreed}, {"unseen", st.unseen}}},
            {"pairs", pairs}, {"options", a.options.ToJson()}, {"valid_pixels", st.fused},
            {"pixels", int64_t(pixels)}, {"reference_nodata_removed", nodata_taken}, {"radiometry", files.RadiometryJson()}, {"seconds", seconds}, {"inputs", {{"scene", io::HashFile(a.scene)}}}};
  io::WriteJsonFile(outputs.File(SidecarPath(a.out, a.sidecar)), j);
  outputs.Commit();
  out << "fuse " << a.ref << ": " << plan.queries.size() << " pairs, " << std::fixed << std::setprecision(1)
      << 100.0 * st.fused / pixels << " % fused, " << 100.0 * st.disagreed / pixels << " % without agreement, "
      << std::setprecision(2) << seconds << " s -> " << a.out << "\n";
}

}  // namespace dimkit::apps
