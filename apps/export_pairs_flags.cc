// dimkit export-pairs SCENE.json --out DIR [--gt GT_DIR] [--layout default|kitti] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"

namespace dimkit::apps {

void AddExportPairsFlags(CLI::App* sub, ExportPairsArgs* a) {
  gt::PairExportOptions& o = a->options;
  sub->add_option("scene", a->scene, "scene manifest (JSON)")->required();
  sub->add_option("--out", a->out, "output folder (index.csv, export.json, <left>-<right>/tNNN/)")->required();
  AddRadiometryFlags(sub, &a->radiometry);
  sub->add_option("--gt", a->gt_dir, "GT folder: <id>/depth.tif (dimkit gt) or <id>.tif; default: made from the Lidar");
  AddIds(sub, "--images", &a->images, "image ids to pair (default: all)");
  sub->add_option("--min-overlap", o.min_overlap, "share of the first image's GT seen by the second")->capture_default_str();
  AddMinMax(sub, "--bh", &o.min_base_to_height, &o.max_base_to_height,
            "B/H window (2 tan(angle / 2) between the lines of sight, as match)");
  sub->add_option("--max-pairs", o.max_pairs, "keep the best pairs by overlap (0 = all)")->capture_default_str();
  sub->add_option("--alpha", o.alpha, "rectification alpha: 1 keeps every pixel (as match), 0 crops to valid")->capture_default_str();
  sub->add_option_function<std::string>(
         "--resample", [&o](const std::string& s) { o.resample = gt::ParseDepthResample(s); },
         "depth resampling: depth-aware | nearest")
      ->type_name("TEXT")
      ->default_str(gt::ToString(o.resample));
  sub->add_option("--discontinuity", o.discontinuity, "depth-aware: relative depth step not interpolated")->capture_default_str();
  sub->add_option("--occlusion-px", o.occlusion_px, "disparity margin of a hiding surface, px")->capture_default_str();
  sub->add_option("--tile", o.tile, "tile side, px")->capture_default_str();
  sub->add_option("--tile-overlap", o.tile_overlap, "pixels shared by neighbouring tiles")->capture_default_str();
  sub->add_option("--min-valid", o.min_valid, "skip tiles with a smaller share of known disparity")->capture_default_str();
  sub->add_option("--layout", o.layout, "default, or kitti: also uint16 PNG disparities x256 and PNG images")->capture_default_str();
  sub->footer(
      "Each tile folder holds left.tif, right.tif (8-bit, rectified: left (u, v) is right (u - d, v)),\n"
      "disparity.tif (float32, NaN = unknown), occlusion.tif (0 visible, 1 hidden in the right image,\n"
      "2 outside it) and pair.json (ids, homographies, focal, baseline, tile box).\n"
      "Examples:\n"
      "  dimkit export-pairs data-samples/default/truth/scene.json --gt data-samples/default/truth/depth --out pairs\n"
      "  dimkit gt scene.json --out gt && dimkit export-pairs scene.json --gt gt --out pairs --tile 512 --layout kitti");
}

}  // namespace dimkit::apps
