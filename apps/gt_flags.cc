// dimkit gt SCENE.json --out DIR [--images id,id] [--report] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"

namespace dimkit::apps {

void AddGtFlags(CLI::App* sub, GtArgs* a) {
  gt::GtOptions& o = a->options;
  sub->add_option("SCENE.json", a->scene, "scene manifest")->required();
  sub->add_option("--out", a->out, "output folder: <id>/depth.tif, depth_sparse.tif, source.tif, visibility.json; gt.json")->required();
  AddIds(sub, "--images", &a->images, "image ids (default: all)");
  sub->add_flag("--all-tiles", a->all_tiles,
                "read every Lidar file for every image (default: only those whose header bounds meet the image)");
  sub->add_flag("--report", a->report, "compare with the scene's exact truth (synthetic scenes): report.md, report.json");
  sub->add_option("--truth", a->truth, "truth folder (default: 'truth' beside the manifest)");
  sub->add_option("--margin", o.reproject.margin_px, "keep points this many pixels outside the image")->capture_default_str();
  sub->add_option("--drop-classes", o.reproject.drop_classes, "LAS classes removed first")->delimiter(',')->capture_default_str();
  sub->add_flag("--remove-outliers", o.reproject.remove_outliers, "PCL statistical outlier removal first");
  sub->add_option("--k", o.visibility.k, "image-plane neighbours of the visibility score")->capture_default_str();
  sub->add_option("--v-threshold", o.visibility.v_threshold, "keep when V >= this")->capture_default_str();
  sub->add_option("--max-iterations", o.visibility.max_iterations, "visibility passes")->capture_default_str();
  sub->add_option("--gap", o.visibility.gap_m, "range gap (m) that makes a point occludable")->capture_default_str();
  sub->add_option("--surround", o.visibility.surround_deg, "front points must leave no angular gap this large (degrees)")->capture_default_str();
  sub->add_option("--near-front", o.visibility.near_front_px,
                  "a point in front by more than the gap within this many pixels hides a point, surrounding or not (0 = off)")
      ->capture_default_str();
  sub->add_flag("!--no-guards", o.visibility.guards, "Biasutti's score alone (no gap / surround guards)");
  sub->add_flag("!--no-walls", o.visibility.walls, "no 2.5-D wall test (points behind unsampled facades stay)");
  sub->add_option("--wall-min-height", o.visibility.wall_min_height_m, "height drop (m) that makes a roof edge stand on a wall")->capture_default_str();
  sub->add_option("--max-edge", o.densify.max_edge_px, "longest triangle edge, px (0 = 3 x mean point spacing)")->capture_default_str();
  sub->add_option("--rim", o.densify.rim_spacings, "long triangles and slivers fill pixels this many point spacings from a vertex (0 = none)")->capture_default_str();
  sub->add_option("--edge-fill", o.densify.edge_fill_spacings,
                  "triangles across a discontinuity fill pixels this many point spacings from a vertex, with its value (0 = none)")
      ->capture_default_str();
  sub->footer("Examples:\n"
              "  dimkit gt scene/scene.json --out gt\n"
              "  dimkit gt scene/truth/scene.json --out gt-true --report   # quality against exact truth");
}

}  // namespace dimkit::apps
