// dimkit match SCENE.json --ref ID --out DEPTH.tif: the scene read (SceneFiles), the match
// planned (matching/plan.h: queries, range, priors, tile), run (matching::RunMatchPlan), and the
// depth (or height) map, its confidence and its sidecar written together.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/memory.h"
#include "core/radiometry.h"
#include "matching/options.h"
#include "matching/plan.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct MatchOptions {
  std::string scene, ref, out;
  std::string confidence;       // optional raster of the SGM confidence
  std::string sidecar;          // default: --out with .json
  std::string consistency_dir;  // the queries' own depth maps, <id>.tif
  matching::MatchPlanOptions plan;
  matching::SimilarityOptions similarity;
  matching::MatchOptions options;
  MemoryLimit memory;
  RadiometryOptions radiometry;  // --radiometry, --band
  std::string dem, dem_geoid;    // --dem, --dem-geoid
  void Check() const;
  nlohmann::json ToJson() const;
};

struct MatchResult {
  std::string out, sidecar, ref;
  size_t queries = 0;
  bool height = false;  // RPC reference: the values are ellipsoidal heights, not depths
  double range_min = 0, range_max = 0;
  std::string range_source;
  int hypotheses = 0;
  double valid_percent = 0, seconds = 0;
  nlohmann::json sidecar_json;  // what the sidecar holds
  std::string Brief() const;    // one line: queries, range, hypotheses, valid share, time
  nlohmann::json ToJson() const { return sidecar_json; }
};

MatchResult RunMatch(const MatchOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
