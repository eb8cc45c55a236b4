// dimkit synth: the scene generated in memory (sim/), then every file written under a staged
// folder that replaces --out whole.
#include "pipelines/synth.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "core/version.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "pipelines/output_checks.h"
#include "sim/synthetic_scene.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;

namespace {

// Writes every file of the scene under `dir` (which must exist and be empty).
void WriteScene(const sim::SyntheticScene& s, const fs::path& dir, double seconds, double tile_m) {
  Scene manifest;
  manifest.name = s.options.name;
  manifest.crs = s.options.crs;
  manifest.gsd = s.options.cameras.gsd_m;
  for (const auto& v : s.views) {
    const std::string image = (dir / "images" / (v.id + ".tif")).string();
    const std::string camera = (dir / "cameras" / (v.id + ".json")).string();
    if (v.image16.Empty()) {
      io::WriteImage8(image, v.image);
    } else {
      io::WriteImage16(image, v.image16, s.options.render.nbits_tag ? s.options.render.bits : 0);
    }
    const std::string truth_camera = (dir / "truth" / "cameras" / (v.id + ".json")).string();
    if (v.true_rpc) {
      // RPC00B beside each camera JSON, in the _RPC.TXT form GDAL reads.
      const std::string given_rpc = (dir / "cameras" / (v.id + "_RPC.TXT")).string();
      const std::string true_rpc = (dir / "truth" / "cameras" / (v.id + "_RPC.TXT")).string();
      io::WriteRpcTxt(given_rpc, *v.given_rpc);
      io::WriteRpcTxt(true_rpc, *v.true_rpc);
      io::WriteRpcCamera(camera, v.image.Width(), v.image.Height(), given_rpc, {0, 0, 0, 0, 0, 0});
      io::WriteRpcCamera(truth_camera, v.image.Width(), v.image.Height(), true_rpc, {0, 0, 0, 0, 0, 0});
    } else {
      io::WritePinholeCamera(camera, dynamic_cast<const PinholeCamera&>(*v.given_camera));
      io::WritePinholeCamera(truth_camera, dynamic_cast<const PinholeCamera&>(*v.true_camera));
    }
    io::WriteFloatGeoTiff((dir / "truth" / "depth" / (v.id + ".tif")).string(), v.depth);
    io::WriteImage8((dir / "truth" / "masks" / (v.id + "_lidar_seen.png")).string(), v.lidar_seen);
    manifest.images.push_back({v.id, image, camera});
  }
  for (const auto& o : s.occlusions) {
    const std::string name = "occlusion_" + s.views[o.from].id + "_" + s.views[o.to].id + ".png";
    io::WriteImage8((dir / "truth" / "masks" / name).string(), o.hidden);
  }
  io::LasWriterOptions las;
  las.version_minor = 4;
  las.crs_wkt = "";  // the manifest's crs is the reference; a WKT VLR would need PROJ here
  if (tile_m <= 0) {
    const std::string lidar = (dir / "lidar" / "lidar.las").string();
    io::WriteLas(lidar, s.lidar, las);
    manifest.lidar.push_back(lidar);
  } else {
    // A grid of tiles on multiples of tile_m, named by their south-west corner in metres.
    std::map<std::pair<int64_t, int64_t>, PointCloud> tiles;
    for (size_t i = 0; i < s.lidar.Size(); ++i) {
      const auto key = std::make_pair(int64_t(std::floor(s.lidar.x[i] / tile_m)), int64_t(std::floor(s.lidar.y[i] / tile_m)));
      PointCloud& t = tiles[key];
      t.PushBack(s.lidar.x[i], s.lidar.y[i], s.lidar.z[i], s.lidar.classification[i], s.lidar.return_number[i],
                 s.lidar.number_of_returns[i], s.lidar.intensity[i]);
    }
    for (const auto& [key, cloud] : tiles) {
      const std::string lidar = (dir / "lidar" /
                                 StrCat("tile_", int64_t(key.first * tile_m), "_", int64_t(key.second * tile_m), ".las"))
                                    .string();
      io::WriteLas(lidar, cloud, las);
      manifest.lidar.push_back(lidar);
    }
  }
  manifest.gcp_ground = (dir / "gcp" / "ground.csv").string();
  manifest.gcp_observations = (dir / "gcp" / "observations.csv").string();
  io::WriteGroundPoints(manifest.gcp_ground, s.ground_points);
  io::WriteObservations(manifest.gcp_observations, s.observations);
  io::WriteScene((dir / "scene.json").string(), manifest);
  // The same scene with the true cameras: GT quality can be measured apart from misregistration.
  Scene truth = manifest;
  for (auto& im : truth.images) im.camera_path = (dir / "truth" / "cameras" / (im.id + ".json")).string();
  truth.name = manifest.name + " (true cameras)";
  io::WriteScene((dir / "truth" / "scene.json").string(), truth);

  nlohmann::json meta;
  meta["generator"] = StrCat("dimkit synth ", Version());
  meta["config"] = sim::SynthOptionsToJson(s.options);
  meta["rebuild"] = "dimkit synth --out DIR --config synth.json (the 'config' object)";
  meta["stats"] = {{"buildings", s.buildings}, {"trees", s.trees}, {"cars", s.cars},
                   {"views", s.views.size()}, {"lidar_points", s.lidar.Size()},
                   {"lidar_pulses", s.lidar_pulses}, {"lidar_outliers", s.lidar_outliers},
                   {"lidar_seen_radius_m", s.lidar_seen_radius_m},
                   {"gcps", s.ground_points.size()}, {"gcp_observations", s.observations.size()},
                   {"occlusion_pairs", s.occlusions.size()}, {"seconds", seconds}};
  if (!s.views.empty() && s.views.front().true_rpc) {
    double worst = 0;
    for (const auto& v : s.views) worst = std::max(worst, v.rpc_fit_residual_px);
    meta["stats"]["rpc_fit_max_residual_px"] = worst;
    nlohmann::json bias = nlohmann::json::object();
    for (const auto& v : s.views) bias[v.id] = v.rpc_bias_px;
    meta["stats"]["rpc_bias_px"] = bias;
  }
  meta["truth"] = {
      {"depth", "truth/depth/<id>.tif: z-depth (pinhole) or ellipsoidal height (rpc) in metres through truth/cameras/<id>.json, NaN = no surface"},
      {"lidar_seen", "truth/masks/<id>_lidar_seen.png: 255 where a Lidar point lies on the same face within lidar_seen_radius_m"},
      {"occlusion", "truth/masks/occlusion_<a>_<b>.png: 255 where the surface at a pixel of a is hidden in b or outside it"},
      {"cameras", "cameras/<id>.json are the true cameras perturbed by 'misregistration'"}};
  io::WriteJsonFile((dir / "synth.json").string(), meta);
}

}  // namespace

void SynthOptions::Check() const { DIMKIT_REQUIRE(!out.empty(), "--out: required (the scene's folder)"); }

nlohmann::json SynthOptions::ToJson() const {
  nlohmann::json j = {{"out", out}, {"config", config}};
  j["seed"] = seed ? nlohmann::json(*seed) : nlohmann::json(nullptr);
  return j;
}

std::string SynthResult::Brief() const {
  std::ostringstream s;
  s << "synth: " << views << " views, " << lidar_points << " Lidar points, " << gcps << " GCPs, " << buildings
    << " buildings in " << seconds << " s -> " << manifest << "\n";
  return s.str();
}

nlohmann::json SynthResult::ToJson() const {
  return {{"manifest", manifest}, {"views", views}, {"lidar_points", lidar_points}, {"gcps", gcps},
          {"buildings", buildings}, {"seconds", seconds}};
}

SynthResult RunSynth(const SynthOptions& a, const Log& /*log*/) {
  a.Check();
  sim::SynthOptions options;
  if (!a.config.empty()) options = sim::SynthOptionsFromJson(io::ReadJsonFile(a.config), a.config);
  if (a.seed) options.seed = *a.seed;
  try {
    options.Check();
  } catch (const InputError& e) {
    throw InputError(StrCat(a.config.empty() ? "options" : a.config, ": ", e.what()));
  }
  const fs::path dir = fs::absolute(a.out).lexically_normal();
  CheckOutputPaths({{"--config", a.config}}, {{"--out", (dir / "synth.json").string()}});
  // Staged whole beside --out and swapped in at the end; an existing folder that is not an
  // earlier synth output is refused here, before any work.
  io::StagedFolder stage(dir.string(), "synth.json");
  const auto t0 = std::chrono::steady_clock::now();
  const sim::SyntheticScene scene = sim::GenerateSyntheticScene(options, Progress::DefaultEnabled());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WriteScene(scene, stage.Path(), seconds, options.lidar.tile_m);
  stage.Commit();
  SynthResult r;
  r.manifest = (dir / "scene.json").string();
  r.views = scene.views.size();
  r.lidar_points = scene.lidar.Size();
  r.gcps = scene.ground_points.size();
  r.buildings = scene.buildings;
  r.seconds = seconds;
  return r;
}

}  // namespace dimkit::pipelines
