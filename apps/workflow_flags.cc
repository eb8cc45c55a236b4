// dimkit workflow SCENE.json --out DIR [--stages ...] [--tile W,H] ...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddWorkflowFlags(CLI::App* sub, WorkflowArgs* a) {
  sub->add_option("SCENE.json", a->scene, "scene manifest")->required();
  sub->add_option("--out", a->out, "workflow folder: Snakefile, config.yaml; every output lands under it")->required();
  sub->add_option("--stages", a->stages, "comma separated: coregister, gt, match, eval, report")->capture_default_str();
  sub->add_option("--tile", a->tile, "W,H: match each reference in tiles of this size (joined by mosaic)");
  sub->add_option("--tile-margin", a->tile_margin, "px of context around each tile")->capture_default_str();
  sub->add_option("--num-views", a->num_views, "queries per reference (match --num-views)")->capture_default_str();
  sub->add_option("--match-args", a->match_args, "more flags for every dimkit match, as one string");
  sub->add_option("--job-threads", a->threads, "threads per job (what a cluster grants each)")->capture_default_str();
  sub->add_option("--gsd", a->gsd, "GSD for eval, metres (default: the scene's)");
  sub->add_option("--dimkit", a->dimkit, "the dimkit binary the jobs run (default: this one)");
  sub->footer(
      "Examples:\n"
      "  dimkit workflow block/scene.json --out runs/block\n"
      "  cd runs/block && snakemake --cores 2\n"
      "  dimkit workflow block/scene.json --out runs/block --tile 2000,2000 --job-threads 8\n"
      "  cd runs/block && snakemake --jobs 200 --cluster \"sbatch --parsable --cpus-per-task={threads} \\\n"
      "      --mem={resources.mem_mb} --time={resources.runtime}\" --cluster-cancel scancel");
}

}  // namespace dimkit::apps
