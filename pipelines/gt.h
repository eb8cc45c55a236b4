// dimkit gt SCENE.json --out DIR: per-image GT depth from the scene's Lidar (gt/pipeline.h:
// reproject, visibility, walls, closest, densify), each image reading only the Lidar tiles its
// view can meet; with `report`, each GT scored against the scene's exact truth (gt/quality.h).
// The folder is staged whole and swapped in at the end.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gt/gt_options.h"
#include "gt/quality.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct GtOptions {
  std::string scene, out;
  std::string truth;                // the truth folder for `report`; "" = found beside the scene
  std::vector<std::string> images;  // ids; empty = all
  bool report = false;              // score each GT against the exact truth (synthetic scenes)
  bool all_tiles = false;           // read every Lidar file for every image (no selection by bounds)
  gt::GtOptions options;
  void Check() const;
  nlohmann::json ToJson() const;
};

struct GtResult {
  std::string summary;  // DIR/gt.json
  // Each image's quality against the truth (with `report`; else empty).
  std::vector<std::pair<std::string, gt::GtQuality>> quality;
  std::string report_markdown;  // with `report`
  nlohmann::json summary_json;  // what gt.json holds
  std::string Brief() const { return report_markdown; }
  nlohmann::json ToJson() const { return summary_json; }
};

// Prints a line per image on log.Out() as it completes, warnings on log.Err().
GtResult RunGt(const GtOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
