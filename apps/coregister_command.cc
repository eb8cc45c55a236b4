// dimkit coregister SCENE.json --out CORRECTED.json [--report DIR]
#include <filesystem>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "core/error.h"
#include "gt/coregister.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace fs = std::filesystem;

gt::CoregisterReport RunCoregister(const std::string& scene_path, const std::string& out,
                                   const std::string& report_dir, const gt::CoregisterOptions& o,
                                   std::ostream& log) {
  o.Check();
  const Scene scene = io::ReadScene(scene_path);
  DIMKIT_REQUIRE(!scene.gcp_ground.empty(), scene_path, ": the scene has no 'gcp' (ground and observations CSVs)");
  const auto ground = io::ReadGroundPoints(scene.gcp_ground);
  const auto obs = io::ReadObservations(scene.gcp_observations);
  std::vector<std::unique_ptr<Camera>> cams;
  std::vector<const Camera*> ptrs;
  for (const auto& im : scene.images) {
    cams.push_back(io::ReadCamera(im.camera_path, scene.crs));
    ptrs.push_back(cams.back().get());
  }
  std::vector<Image8> images;
  std::vector<const Image8*> image_ptrs;
  if (o.tie_points) {
    for (const auto& im : scene.images) images.push_back(io::ReadGrey8(im.image_path));
    for (const auto& im : images) image_ptrs.push_back(&im);
  }
  gt::CoregisterReport report;
  const auto corrected = gt::Coregister(scene, ptrs, ground, obs, o, &report, image_ptrs);
  // The corrected manifest and its cameras (beside it, in <stem>_cameras/).
  const fs::path out_path = fs::absolute(out);
  const fs::path cam_dir = out_path.parent_path() / (out_path.stem().string() + "_cameras");
  Scene s = scene;
  for (size_t i = 0; i < s.images.size(); ++i) {
    const std::string path = (cam_dir / (s.images[i].id + ".json")).string();
    if (const auto* p = dynamic_cast<const PinholeCamera*>(corrected[i].get())) {
      io::WritePinholeCamera(path, *p);
    } else {
      const auto* r = dynamic_cast<const RpcCamera*>(corrected[i].get());
      const nlohmann::json raw = io::ReadJsonFile(scene.images[i].camera_path);
      io::WriteRpcCamera(path, r->Width(), r->Height(), io::ResolvePath(scene.images[i].camera_path, raw["rpc"]),
                         r->correction());
    }
    s.images[i].camera_path = path;
  }
  s.name = scene.name + " (co-registered)";
  io::WriteScene(out_path.string(), s);
  if (!report_dir.empty()) {
    io::WriteJsonFile((fs::path(report_dir) / "coregister.json").string(), report.ToJson());
    io::WriteTextFile((fs::path(report_dir) / "coregister.md").string(), report.Markdown());
  }
  int flagged = 0;
  for (const auto& r : report.observations) flagged += r.flagged;
  if (report.tie_tracks > 0)
    log << "coregister: " << report.tie_tracks << " tie tracks, " << report.tie_observations
        << " tie observations kept, RMSE " << report.tie_rmse_px << " px\n";
  log << "coregister: RMSE " << report.rmse_before << " px -> " << report.rmse_after << " px, "
      << flagged << " flagged observation(s) -> " << out_path.string() << "\n";
  for (const auto& im : report.images)
    if (!im.note.empty()) log << "coregister: image " << im.id << ": " << im.note << "\n";
  return report;
}

void SetupCoregister(CLI::App* sub, std::ostream* out, std::ostream* /*err*/) {
  struct Args {
    std::string scene, out, report;
    std::vector<std::string> freeze;
    gt::CoregisterOptions o;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("SCENE.json", a->scene, "scene manifest with 'gcp'")->required();
  sub->add_option("--out", a->out, "corrected manifest; its cameras go to <stem>_cameras/ beside it")->required();
  sub->add_option("--report", a->report, "folder for coregister.json and coregister.md");
  sub->add_flag("--refine-intrinsics", a->o.refine_intrinsics, "also adjust f, cx, cy, k1, k2 per camera group");
  sub->add_option("--freeze", a->freeze, "intrinsics kept fixed when refining (default k3,p1,p2)")->delimiter(',');
  sub->add_flag("!--soft-ground", a->o.fixed_ground, "let ground points move within sx, sy, sz");
  sub->add_option("--prior-rotation", a->o.prior_rotation_deg, "pose prior, degrees")->capture_default_str();
  sub->add_option("--prior-position", a->o.prior_position_m, "pose prior, metres")->capture_default_str();
  sub->add_option("--flag-sigma", a->o.flag_sigma, "flag |d| > this x sqrt(2) su (the RMS of a 2-D residual)")->capture_default_str();
  sub->add_flag("!--keep-flagged", a->o.reject_flagged, "no second pass without the flagged observations");
  sub->add_flag("--rpc-affine", a->o.rpc_affine, "RPC images: 6-parameter affine bias instead of a shift");
  sub->add_flag("--tie-points", a->o.tie_points, "also adjust SIFT tie points between the images (Huber loss)");
  sub->add_option("--tie-features", a->o.tie_features, "SIFT features per image")->capture_default_str();
  sub->footer("Example:\n  dimkit coregister scene/scene.json --out corrected/scene.json --report corrected");
  sub->callback([a, out] {
    if (!a->freeze.empty()) a->o.frozen_intrinsics = std::set<std::string>(a->freeze.begin(), a->freeze.end());
    RunCoregister(a->scene, a->out, a->report, a->o, *out);
  });
}

}  // namespace dimkit::apps
