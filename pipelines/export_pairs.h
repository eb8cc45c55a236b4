// dimkit export-pairs SCENE.json --out DIR [--gt GT_DIR] [--layout default|kitti]: epipolar
// training pairs with disparity GT and occlusion masks, in tiles (gt/training_pairs.h); each
// tile folder is a pair in the layout of docs/formats.md, DIR/index.csv lists every tile. The
// folder is staged whole and swapped in at the end (io::StagedFolder): a failure or an
// interrupt leaves the earlier export complete, or nothing.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/radiometry.h"
#include "gt/training_pairs.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct ExportPairsOptions {
  std::string scene, out;
  std::string gt_dir;               // GT depth per image; "" = computed from the scene's Lidar
  std::vector<std::string> images;  // ids; empty = all
  gt::PairExportOptions options;
  RadiometryOptions radiometry;     // --radiometry, --band
  void Check() const;
  nlohmann::json ToJson() const;
};

struct ExportPairsResult {
  std::string out;
  int pairs = 0;
  int64_t tiles = 0, tiles_skipped = 0;
  double min_valid = 0, seconds = 0;
  nlohmann::json summary_json;  // what DIR/export.json holds
  std::string Brief() const;
  nlohmann::json ToJson() const { return summary_json; }
};

// Prints a line per pair on log.Out() as it is written.
ExportPairsResult RunExportPairs(const ExportPairsOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
