// dimkit fuse SCENE.json --ref ID --out DEPTH.tif [--views id,id] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"

namespace dimkit::apps {

void AddFuseFlags(CLI::App* sub, FuseArgs* a) {
  sub->add_option("scene", a->scene, "scene manifest (JSON)")->required();
  sub->add_option("--ref", a->ref, "id of the reference image")->required();
  sub->add_option("--out", a->out, "fused depth raster, .tif or .pfm")->required();
  AddRadiometryFlags(sub, &a->radiometry);
  AddDemFlags(sub, &a->dem, &a->dem_geoid, &a->plan.dem_margin);
  AddIds(sub, "--views", &a->plan.views, "query image ids (default: chosen automatically)");
  AddViewSelectionFlags(sub, &a->plan.selection);
  AddOptionalMinMax(sub, "--depth-range", &a->plan.range, "depth range, metres (default: Lidar bounds, else SIFT matches)");
  sub->add_option("--tolerance", a->fuse.tolerance, "relative depth agreement of the pairwise maps")->capture_default_str();
  sub->add_option("--min-agree", a->fuse.min_agree, "pairwise depths that must agree (capped by the pairs)")->capture_default_str();
  sub->add_option("--pairs-dir", a->pairs_dir, "also write each pairwise depth map here (<ref>-<query>.tif)");
  sub->add_option("--sidecar", a->sidecar, "JSON sidecar (default: --out with .json)");
  AddSimilarityFlags(sub, &a->similarity);
  AddMatcherFlags(sub, &a->options);
  sub->footer(
      "Late fusion, the baseline of MV-DeepSimNets: stereo on each rectified (reference, query) pair,\n"
      "mapped back to the reference, then the median of the depths within --tolerance of the median.\n"
      "Examples:\n"
      "  dimkit fuse data-samples/default/truth/scene.json --ref v02 --views v01,v03 --out v02_late.tif\n"
      "  dimkit fuse scene.json --ref v02 --similarity cosine --model models/m/model.json --out v02_late.tif");
}

}  // namespace dimkit::apps
