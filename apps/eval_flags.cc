// dimkit eval --pred P --gt G --gsd M [--mask [NAME=]PATH]... [--json OUT.json] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"

namespace dimkit::apps {

void AddEvalFlags(CLI::App* sub, EvalArgs* a) {
  eval::EvalOptions& o = a->options;
  sub->add_option("--pred", a->pred, "predicted depth / height / disparity raster")->required();
  sub->add_option("--gt", a->gt, "ground-truth raster, same units")->required();
  AddRadiometryFlags(sub, &a->radiometry);
  sub->add_option("--gsd", o.gsd,
                  "ground sampling distance (units of the rasters: m, or px); required but with --dsm, where "
                  "it defaults to the reference DSM's cell size");
  sub->add_option("--mask", a->masks,
                  "evaluation mask, [NAME=]PATH; repeatable: 'metrics' is for the first, "
                  "'by_mask' holds all");
  sub->add_option("--json", a->json_out, "write the metrics of docs/metrics.md as JSON");
  sub->add_option("--threshold", o.threshold, "inlier threshold t")->capture_default_str();
  sub->add_option("--multipliers", o.multipliers, "x of D_x*GSD, comma separated")->delimiter(',')->capture_default_str();
  sub->add_option("--gt-scale", o.gt_scale, "divide stored GT values by S (Middlebury PNG: 4, 8, 16)")->capture_default_str();
  sub->add_option("--pred-scale", o.pred_scale, "divide stored predicted values by S")->capture_default_str();
  sub->add_flag("--zero-invalid", o.zero_invalid, "0 means no data (PNG / integer inputs)");
  sub->add_option("--mask-min", o.mask_min, "a mask pixel is used where its value >= V (Middlebury: 255)")->capture_default_str();
  sub->add_option("--label", a->label, "name of this run in reports (default: the prediction's file name)");
  sub->add_option("--tag", a->tags, "KEY=VALUE attached to the run (method, views, prior...); repeatable");
  sub->add_flag("--auto-masks", a->auto_masks,
                "also report a depth-discontinuity band from the GT, and textureless areas of --image");
  sub->add_option("--image", a->image, "reference image (for the textureless mask)");
  eval::AutoMaskOptions& m = a->auto_mask;
  sub->add_option("--disc-threshold", m.disc_threshold, "GT jump that makes a discontinuity (0 = 5 x gsd)")->capture_default_str();
  sub->add_option("--disc-radius", m.disc_radius, "dilation of the discontinuity band, pixels")->capture_default_str();
  sub->add_option("--textureless-std", m.textureless_std, "grey-level std below which a 9x9 window is textureless")->capture_default_str();
  sub->add_option("--error-map", a->error_map, "PNG of the signed error (diverging colours, NaN grey)");
  sub->add_option("--error-range", a->error_range, "error that saturates the colours (default: --threshold)");
  sub->add_option("--hillshade", a->hillshade, "PNG hillshade of the prediction");
  sub->add_option("--histogram", a->histogram_csv, "CSV of the |e| histogram (bins of gsd/4) and cumulative curve");
  sub->add_flag("--dsm", a->dsm,
                "--pred and --gt are DSMs, each on its own grid and CRS: the prediction is resampled onto the "
                "reference's grid, co-registered (Nuth & Kaab) and evaluated overall and by slope class");
  sub->add_flag("--no-coregister", a->no_coregister, "--dsm: compare without the Nuth & Kaab shift");
  sub->add_option("--pred-heights", a->pred_heights,
                  "--dsm: vertical datum of --pred: ellipsoid, geoid or same (as --gt's, no conversion)")
      ->capture_default_str();
  sub->add_option("--gt-heights", a->gt_heights, "--dsm: vertical datum of --gt: ellipsoid, geoid or same")
      ->capture_default_str();
  sub->add_option("--geoid", a->geoid,
                  "--dsm: geoid undulation grid (e.g. egm96_15.gtx) converting --pred's heights to --gt's datum");
  sub->add_option("--grid", a->grid,
                  "--dsm: compare on the grid of gt, of pred, or auto (gt's unless it is in degrees and pred's "
                  "is metric)")
      ->capture_default_str();
  sub->add_option("--diff", a->diff_out, "--dsm: GeoTIFF of the difference pred - gt after co-registration");
  sub->add_option("--slope-classes", a->slope_classes,
                  "--dsm: slope class bounds in percent on the reference (demcompare's)")
      ->delimiter(',')
      ->capture_default_str();
  eval::NuthKaabOptions& nk = a->nuth_kaab;
  sub->add_option("--nk-iterations", nk.max_iterations, "--dsm: most Nuth & Kaab iterations (1 to 100)")->capture_default_str();
  sub->add_option("--nk-tolerance", nk.tolerance_cells, "--dsm: stop when a step moves less (cells)")
      ->capture_default_str();
  sub->add_option("--nk-min-cells", nk.min_cells, "--dsm: sloped cells Nuth & Kaab needs")->capture_default_str();
  sub->footer(
      "Examples:\n"
      "  dimkit eval --pred depth.tif --gt truth/depth/v00.tif --gsd 0.08 --json run.json\n"
      "  dimkit eval --pred alg.png --gt groundtruth.png --gsd 1 --threshold 1000 --gt-scale 16 \\\n"
      "      --pred-scale 16 --zero-invalid --mask-min 255 --mask nonocc=nonocc.png --mask all=all.png\n"
      "  dimkit eval --dsm --pred cars_dsm.tif --gt lidar_dsm.tif --pred-heights ellipsoid --gt-heights geoid \\\n"
      "      --geoid egm96_15.gtx --diff diff.tif --json cars_vs_lidar.json");
}

}  // namespace dimkit::apps
