// dimkit workflow SCENE.json --out DIR [--stages gt,match,eval,report] [--tile W,H] ...
//
// A Snakemake workflow for a block: DIR/Snakefile (one rule per stage, each calling a dimkit
// command; one job per image, per reference, per tile) and DIR/config.yaml (the inputs, and
// per-job threads, memory and runtime from dimkit's own estimates: EstimateJobs). Snakemake then
// runs it on a laptop (--cores N) or a cluster (--slurm), resumes an interrupted run and redoes
// only what an input change invalidates.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "gt/tile_selection.h"
#include "matching/options.h"
#include "matching/plan.h"
#include "pipelines/log.h"
#include "pipelines/match.h"

namespace dimkit::pipelines {

struct WorkflowOptions {
  std::string scene, out;
  std::string tile;        // W,H: match in tiles of this size ("" = whole images)
  std::string match_args;  // extra flags of every match job, as one shell string
  std::string dimkit;      // the dimkit binary the jobs call (default: this one)
  std::string stages = "gt,match,eval,report";
  int threads = 2;       // per job
  int num_views = 2;     // match --num-views of every job
  int tile_margin = matching::MatchPlanOptions().tile_margin;
  std::optional<double> gsd;  // default: the scene's
  void Check() const;
  nlohmann::json ToJson() const;
};

// What one job of an image needs, from dimkit's measured rates (docs/development.md).
struct JobEstimate {
  int64_t mem_mb = 0;
  int64_t runtime_min = 0;  // 3x the measured rate, at least a minute
};
struct ImageJobs {
  JobEstimate gt, match;
  size_t lidar_tiles = 0;
  uint64_t lidar_points = 0;
  int hypotheses = 0;            // of the finest level, against the queries the match will choose
  std::string hypotheses_basis;  // how that figure was found
  std::vector<std::string> tiles;  // x_y_w_h of each match tile ("" when untiled)
};

// GT: ~64 bytes per projected point and ~40 per pixel (dense rasters, Delaunay), plus the
// process; 7.5 s per 10 M points into 24 Mpx measured on 2 cores (docs/gt.md). Match: the
// matcher's own memory estimate for a tile (or the image) with the hypotheses its depth range
// needs against the queries matching::ChooseViews picks; 175 M cells/s measured for NCC on 2
// cores. Runtimes are 3x those rates.
ImageJobs EstimateJobs(int image, const std::vector<const Camera*>& cameras, const std::vector<gt::Box3>& bounds,
                       const std::vector<uint64_t>& counts, int tile_w, int tile_h, int tile_margin, int num_views);

// The words of `match_args` parsed as `dimkit match` parses its flags (the command line's
// business: apps/ gives one); nullptr = only the workflow's own flags are refused.
using MatchArgsParser = std::function<MatchOptions(const std::vector<std::string>& words)>;

struct WorkflowResult {
  std::string snakefile, config, dir;
  size_t images = 0;
  int64_t jobs = 0;
  std::string stages;
  int tile_w = 0, tile_h = 0, threads = 0;
  double core_hours = 0;
  nlohmann::json config_json;
  std::string Brief() const;
  nlohmann::json ToJson() const { return config_json; }
};

WorkflowResult RunWorkflow(const WorkflowOptions& options, const MatchArgsParser& parse_match_args = nullptr,
                           const Log& log = {});

// The words a POSIX shell makes of `s` (the Snakefile hands --match-args to one): blanks split,
// '...' and "..." quote, a backslash escapes the next character. An unterminated quote is an
// InputError naming `flag`.
std::vector<std::string> ShellWords(const std::string& s, const std::string& flag);

}  // namespace dimkit::pipelines
