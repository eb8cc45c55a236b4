#include "pipelines/coregister.h"

#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/dem_io.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;

void CoregisterOptions::Check() const {
  options.Check();
  radiometry.Check();
  DIMKIT_REQUIRE(dem.empty() || options.tie_points, "--dem: a prior on tie points' heights, needs --tie-points");
  DIMKIT_REQUIRE(!dem.empty() || dem_geoid.empty(), "--dem-geoid ", dem_geoid, " given without --dem");
}

nlohmann::json CoregisterOptions::ToJson() const {
  return {{"scene", scene}, {"out", out}, {"report", report}, {"tie_points", options.tie_points},
          {"dem", dem}, {"dem_geoid", dem_geoid}};
}

std::string CoregisterResult::Brief() const {
  std::ostringstream log;
  for (const auto& p : report.rpc_pairs)
    log << "coregister: pair " << p.a << "-" << p.b << ": " << p.tie_points << " tie points, vertical parallax RMS "
        << p.parallax_before << " -> " << p.parallax_after << " px, residual RMS " << p.rms_before << " -> "
        << p.rms_after << " px\n";
  for (const auto& [id, c] : report.rpc_corrections)
    log << "coregister: " << id << " correction [" << c[0] << ", " << c[1] << ", " << c[2] << ", " << c[3] << ", "
        << c[4] << ", " << c[5] << "]\n";
  if (report.tie_tracks > 0)
    log << "coregister: " << report.tie_tracks << " tie tracks, " << report.tie_observations
        << " tie observations kept, RMSE " << report.tie_rmse_px << " px\n";
  log << "coregister: RMSE " << report.rmse_before << " px -> " << report.rmse_after << " px, " << flagged
      << " flagged observation(s) -> " << out << "\n";
  for (const auto& im : report.images)
    if (!im.note.empty()) log << "coregister: image " << im.id << ": " << im.note << "\n";
  return log.str();
}

CoregisterResult RunCoregister(const CoregisterOptions& a, const Log& /*log*/) {
  const std::string& scene_path = a.scene;
  const std::string& out = a.out;
  const std::string& report_dir = a.report;
  const gt::CoregisterOptions& o = a.options;
  o.Check();
  const Scene scene = io::ReadScene(scene_path);
  {
    // The corrected manifest, its cameras in <stem>_cameras/ beside it, the report's two files.
    const fs::path out_path = fs::absolute(out);
    NamedPaths outputs = {{"--out", out}};
    for (const SceneImage& im : scene.images)
      outputs.emplace_back("--out's camera of " + im.id,
                           (out_path.parent_path() / (out_path.stem().string() + "_cameras") / (im.id + ".json")).string());
    if (!report_dir.empty())
      outputs.insert(outputs.end(), {{"--report", (fs::path(report_dir) / "coregister.json").string()},
                                     {"--report", (fs::path(report_dir) / "coregister.md").string()}});
    NamedPaths inputs = SceneInputs(scene, scene_path);
    inputs.insert(inputs.end(), {{"--dem", a.dem}, {"--dem-geoid", a.dem_geoid}});
    CheckOutputPaths(inputs, outputs);
  }
  // Manifest, cameras and report written together or not at all; an existing cameras folder is
  // replaced only when it holds camera files alone (checked here, before any work).
  const fs::path out_path = fs::absolute(out);
  const fs::path cam_dir = out_path.parent_path() / (out_path.stem().string() + "_cameras");
  io::OutputSet files;
  const fs::path staged_cams = files.Folder(cam_dir.string(), "", {".json"});
  DIMKIT_REQUIRE(!scene.gcp_ground.empty() || o.tie_points, scene_path,
                 ": the scene has no 'gcp' (ground and observations CSVs); without GCPs only --tie-points "
                 "(RPC images, oriented relative to one of them) can run");
  std::vector<GroundPoint> ground;
  std::vector<GcpObservation> obs;
  if (!scene.gcp_ground.empty()) {
    ground = io::ReadGroundPoints(scene.gcp_ground);
    obs = io::ReadObservations(scene.gcp_observations);
  }
  std::vector<std::unique_ptr<Camera>> cams;
  std::vector<const Camera*> ptrs;
  for (const auto& im : scene.images) {
    cams.push_back(io::ReadImageCamera(im, scene.crs));
    ptrs.push_back(cams.back().get());
  }
  io::GreyImages grey(a.radiometry);
  std::vector<Image8> images;
  std::vector<const Image8*> image_ptrs;
  if (o.tie_points) {
    for (const auto& im : scene.images) images.push_back(grey.Read8(im.image_path, im.id));
    for (const auto& im : images) image_ptrs.push_back(&im);
  }
  gt::CoregisterReport report;
  a.Check();
  const std::unique_ptr<Terrain> dem = a.dem.empty() ? nullptr : io::OpenDem(a.dem, a.dem_geoid, scene.crs);
  const auto corrected = gt::Coregister(scene, ptrs, ground, obs, o, &report, image_ptrs, dem.get());
  Scene s = scene;
  for (size_t i = 0; i < s.images.size(); ++i) {
    const std::string path = (cam_dir / (s.images[i].id + ".json")).string();
    const std::string staged = (staged_cams / (s.images[i].id + ".json")).string();
    if (const auto* p = dynamic_cast<const PinholeCamera*>(corrected[i].get())) {
      io::WritePinholeCamera(staged, *p);
    } else {
      const auto* r = dynamic_cast<const RpcCamera*>(corrected[i].get());
      const nlohmann::json raw = io::ReadJsonFile(scene.images[i].camera_path);
      std::optional<std::array<double, 2>> origin;
      if (raw.contains("rpc_origin")) origin = raw["rpc_origin"].get<std::array<double, 2>>();
      io::WriteRpcCamera(staged, r->Width(), r->Height(), io::ResolvePath(scene.images[i].camera_path, raw["rpc"]),
                         r->correction(), origin);
    }
    s.images[i].camera_path = path;
  }
  s.name = scene.name + " (co-registered)";
  io::WriteScene(files.File(out_path.string()), s);
  if (!report_dir.empty()) {
    nlohmann::json j = report.ToJson();
    j.update(io::SidecarHeader("coregister"));
    if (o.tie_points) j["radiometry"] = grey.Json();
    io::WriteSidecar(files.File((fs::path(report_dir) / "coregister.json").string()), j);
    io::WriteTextFile(files.File((fs::path(report_dir) / "coregister.md").string()), report.Markdown());
  }
  files.Commit();
  CoregisterResult res;
  res.out = out_path.string();
  for (const auto& r : report.observations) res.flagged += r.flagged;
  res.report = std::move(report);
  return res;
}

}  // namespace dimkit::pipelines
