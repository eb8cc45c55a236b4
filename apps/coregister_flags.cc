// dimkit coregister SCENE.json --out NEW.json [--report DIR] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"

namespace dimkit::apps {

void AddCoregisterFlags(CLI::App* sub, CoregisterArgs* a) {
  gt::CoregisterOptions& o = a->options;
  sub->add_option("SCENE.json", a->scene, "scene manifest (with 'gcp', or RPC images and --tie-points)")->required();
  sub->add_option("--out", a->out, "corrected manifest; its cameras go to <stem>_cameras/ beside it")->required();
  AddRadiometryFlags(sub, &a->radiometry);
  AddDemFlags(sub, &a->dem, &a->dem_geoid, nullptr);
  sub->add_option("--report", a->report, "folder for coregister.json and coregister.md");
  sub->add_flag("--refine-intrinsics", o.refine_intrinsics, "also adjust f, cx, cy, k1, k2 per camera group");
  sub->add_option("--freeze", o.frozen_intrinsics, "intrinsics kept fixed when refining")->delimiter(',')->capture_default_str();
  sub->add_flag("!--soft-ground", o.fixed_ground, "let ground points move within sx, sy, sz");
  sub->add_option("--prior-rotation", o.prior_rotation_deg, "pose prior, degrees")->capture_default_str();
  sub->add_option("--prior-position", o.prior_position_m, "pose prior, metres")->capture_default_str();
  sub->add_option("--flag-sigma", o.flag_sigma, "flag |d| > this x sqrt(2) su (the RMS of a 2-D residual)")->capture_default_str();
  sub->add_flag("!--keep-flagged", o.reject_flagged, "no second pass without the flagged observations");
  sub->add_flag("--rpc-affine", o.rpc_affine, "RPC images: 6-parameter affine bias instead of a shift");
  sub->add_flag("--tie-points", o.tie_points, "also adjust SIFT tie points between the images (Huber loss); RPC images: solve their biases on them, with or without GCPs");
  sub->add_option("--fixed", o.fixed_image, "RPC tie points without GCPs: the image held (default: the first RPC image)");
  sub->add_option("--tie-features", o.tie_features, "SIFT features per image")->capture_default_str();
  sub->footer("Example:\n  dimkit coregister scene/scene.json --out corrected/scene.json --report corrected");
}

}  // namespace dimkit::apps
