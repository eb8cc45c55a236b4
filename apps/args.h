// What each subcommand takes: its XxxArgs (flags bound straight to the library's XxxOptions,
// whose defaults are the command line's: nothing here restates a library default), the flag
// declarations AddXxxFlags (apps/<name>_flags.cc, light: no heavy library) and the work RunXxx
// (apps/<name>_command.cc). The table of commands is apps/command_list.h.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/memory.h"
#include "core/radiometry.h"
#include "eval/dsm_coregistration.h"
#include "eval/masks.h"
#include "eval/metrics.h"
#include "eval/report.h"
#include "gt/coregister.h"
#include "gt/gt_options.h"
#include "gt/training_pairs.h"
#include "io/micmac.h"
#include "matching/consistency.h"
#include "matching/fusion.h"
#include "matching/mosaic.h"
#include "matching/options.h"
#include "matching/plan.h"

namespace CLI {
class App;
}

namespace dimkit::apps {

struct SynthArgs {
  std::string out, config;
  std::optional<uint64_t> seed;  // overrides the configuration's
};

struct CoregisterArgs {
  std::string scene, out, report;
  gt::CoregisterOptions options;
  RadiometryOptions radiometry;  // --radiometry, --band
  std::string dem, dem_geoid;    // --dem, --dem-geoid
};

struct GtArgs {
  std::string scene, out, truth;
  std::vector<std::string> images;  // ids; empty = all
  bool report = false;
  bool all_tiles = false;  // read every Lidar file for every image (no selection by bounds)
  gt::GtOptions options;
};

struct MatchArgs {
  std::string scene, ref, out, confidence, sidecar;
  std::string consistency_dir;  // the queries' own depth maps, <id>.tif
  matching::MatchPlanOptions plan;
  matching::SimilarityOptions similarity;
  matching::MatchOptions options;
  MemoryLimit memory;
  RadiometryOptions radiometry;  // --radiometry, --band
  std::string dem, dem_geoid;    // --dem, --dem-geoid
};

struct StereoArgs {
  std::string left, right, out, confidence, sidecar;
  std::pair<int, int> disparities{0, 0};  // required
  matching::SimilarityOptions similarity;
  matching::MatchOptions options;
  MemoryLimit memory;
  RadiometryOptions radiometry;  // --radiometry, --band
};

struct FuseArgs {
  std::string scene, ref, out, pairs_dir, sidecar;
  matching::MatchPlanOptions plan;  // views and range (fusion has no prior and no tiles)
  matching::SimilarityOptions similarity;
  matching::MatchOptions options;
  matching::FuseOptions fuse;
  RadiometryOptions radiometry;  // --radiometry, --band
  std::string dem, dem_geoid;    // --dem, --dem-geoid
};

struct ExportPairsArgs {
  std::string scene, out, gt_dir;
  std::vector<std::string> images;  // ids; empty = all
  gt::PairExportOptions options;
  RadiometryOptions radiometry;  // --radiometry, --band
};

struct ConvertArgs {
  std::string in, out;
};

struct ImportArgs {
  std::string tool;  // colmap | micmac (the sub-subcommand given)
  std::string source, images, out, transform, crs, name;
  std::vector<std::string> lidar;
  bool tie_points = false;
  bool strict = false;  // refuse orientations whose image is not in --images (default: skip, list)
};

struct MosaicArgs {
  std::vector<std::string> tiles;
  std::string out;
  matching::MosaicOptions options;
};

struct DsmArgs {
  std::vector<std::string> maps;       // depth / height maps of match, fuse, stereo-free runs
  std::vector<std::string> lidar;      // --lidar FILE... (or folders of tiles)
  std::string out, count_out, spread_out, like, crs, lidar_crs, scene, ref;
  std::optional<double> resolution;
  std::vector<double> bounds;          // min_x, min_y, max_x, max_y
  std::string statistic;               // default: median for maps, max for the Lidar
  std::vector<int> classes;
  std::string returns = "any";
  bool keep_noise = false;
  int fill = 0;                        // largest hole filled, cells (0 = none)
};

struct WorkflowArgs {
  std::string scene, out, tile, match_args, dimkit;
  std::string stages = "gt,match,eval,report";
  int threads = 2;       // per job
  int num_views = 2;     // match --num-views of every job
  int tile_margin = matching::MatchPlanOptions().tile_margin;
  std::optional<double> gsd;  // default: the scene's
};

struct EvalArgs {
  std::string pred, gt, json_out, error_map, histogram_csv, hillshade, image, label;
  std::vector<std::string> masks, tags;
  eval::EvalOptions options;
  bool auto_masks = false;
  eval::AutoMaskOptions auto_mask;
  std::optional<double> error_range;  // default: the inlier threshold
  RadiometryOptions radiometry;  // --radiometry, --band
  // --dsm: DSM against a reference DSM on its own grid (docs/dsm.md).
  bool dsm = false;
  bool no_coregister = false;
  std::string pred_heights = "same", gt_heights = "same", geoid, diff_out;
  std::string grid = "auto";  // the grid compared on: gt, pred, or auto
  std::vector<double> slope_classes = {0, 5, 10, 25, 45};
  eval::NuthKaabOptions nuth_kaab;
};

struct ReportArgs {
  std::string out;
  std::vector<std::string> runs;
  eval::ReportOptions options;
};

struct InfoArgs {
  std::vector<std::string> paths;
  bool json = false;
};

struct DemoArgs {
  std::string out = "dimkit-demo";
  std::string scene, model;
  bool quick = false;
};

#define DIMKIT_COMMAND(name, Type, summary)          \
  void Add##Type##Flags(CLI::App* sub, Type##Args* a); \
  void Run##Type(const Type##Args& a, std::ostream& out, std::ostream& err);
#include "apps/command_list.h"
#undef DIMKIT_COMMAND

}  // namespace dimkit::apps
