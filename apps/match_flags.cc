// dimkit match SCENE.json --ref ID --out DEPTH.tif [--views id,id] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"
#include "core/error.h"

namespace dimkit::apps {

void AddMatchFlags(CLI::App* sub, MatchArgs* a) {
  matching::MatchPlanOptions& plan = a->plan;
  sub->add_option("scene", a->scene, "scene manifest (JSON)")->required();
  sub->add_option("--ref", a->ref, "id of the reference image")->required();
  sub->add_option("--out", a->out, "depth (pinhole) or height (RPC) raster, .tif or .pfm")->required();
  AddRadiometryFlags(sub, &a->radiometry);
  AddDemFlags(sub, &a->dem, &a->dem_geoid, &a->plan.dem_margin);
  AddIds(sub, "--views", &plan.views, "query image ids (default: chosen automatically)");
  AddViewSelectionFlags(sub, &plan.selection);
  AddOptionalMinMax(sub, "--depth-range", &plan.range,
                    "depth (or height) range, metres (default: Lidar bounds, else SIFT matches)");
  sub->add_option("--step-px", a->options.hypotheses.step_px, "largest query-pixel motion per hypothesis step")->capture_default_str();
  sub->add_option("--max-hypotheses", a->options.hypotheses.max_hypotheses, "refuse ranges needing more")->capture_default_str();
  sub->add_option_function<std::string>(
         "--prior", [&plan](const std::string& s) { plan.prior = matching::ParsePriorKind(s); },
         "geometry prior of learned features: none | epipolar | homography")
      ->type_name("TEXT")
      ->default_str(matching::ToString(plan.prior));
  sub->add_option_function<std::string>(
         "--rotate", [&plan](const std::string& s) { plan.rotate = matching::ParseRotate(s); },
         "turn pairs so that parallax runs along rows: auto | 0 | 90")
      ->type_name("TEXT")
      ->default_str(matching::ToString(plan.rotate));
  AddSimilarityFlags(sub, &a->similarity);
  sub->add_option("--confidence", a->confidence, "also write the SGM confidence raster here");
  sub->add_option("--sidecar", a->sidecar, "JSON sidecar (default: --out with .json)");
  sub->add_option("--max-memory", a->memory.max_gb, "GB; refuse a match estimated above (0 = 80 % of RAM)")->capture_default_str();
  sub->add_option_function<std::string>(
         "--tile",
         [&plan](const std::string& s) {
           const std::vector<int> v = ParseInts(s, 4, "--tile", "X0,Y0,W,H");
           plan.tile = matching::TileRequest{v[0], v[1], v[2], v[3]};
         },
         "match this tile of the reference only (plus --tile-margin of context); the output covers the "
         "region matched, the sidecar says where (dimkit mosaic joins tiles)")
      ->type_name("X0,Y0,W,H");
  sub->add_option("--tile-margin", plan.tile_margin, "px of context matched around a tile")->capture_default_str();
  sub->add_option("--consistency", a->consistency_dir,
                  "folder of the queries' own depth maps (<id>.tif): keep only pixels they confirm");
  matching::ConsistencyOptions& c = plan.consistency;
  sub->add_option("--consistency-px", c.max_reprojection_px, "round-trip reprojection limit, px")->capture_default_str();
  sub->add_option("--consistency-rel", c.max_relative_value, "depth agreement, relative")->capture_default_str();
  sub->add_option("--consistency-height", c.max_height_m, "height agreement (RPC), m")->capture_default_str();
  sub->add_option("--consistency-min", c.min_agreeing, "queries that must agree")->capture_default_str();
  AddMatcherFlags(sub, &a->options);
  sub->footer(
      "Examples:\n"
      "  dimkit match data-samples/default/scene.json --ref v00 --out v00_depth.tif\n"
      "  dimkit match scene.json --ref v02 --views v01,v03 --aggregation best-k --best-k 2 \\\n"
      "      --depth-range 60,130 --confidence v02_conf.tif --out v02_depth.tif");
}

}  // namespace dimkit::apps
