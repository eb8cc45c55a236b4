// dimkit fuse SCENE.json --ref ID --out DEPTH.tif: the queries and range planned as for match
// (matching/plan.h), a two-view depth map of the reference with each query
// (matching::PairwiseDepth), fused (matching::FuseDepths); everything written together.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/radiometry.h"
#include "matching/fusion.h"
#include "matching/options.h"
#include "matching/plan.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct FuseOptions {
  std::string scene, ref, out, pairs_dir, sidecar;
  matching::MatchPlanOptions plan;  // views and range (fusion has no prior and no tiles)
  matching::SimilarityOptions similarity;
  matching::MatchOptions options;
  matching::FuseOptions fuse;
  RadiometryOptions radiometry;  // --radiometry, --band
  std::string dem, dem_geoid;    // --dem, --dem-geoid
  void Check() const;
  nlohmann::json ToJson() const;
};

struct FuseResult {
  std::string out, sidecar, ref;
  size_t pairs = 0;
  double fused_percent = 0, disagreed_percent = 0, seconds = 0;
  nlohmann::json sidecar_json;
  std::string Brief() const;
  nlohmann::json ToJson() const { return sidecar_json; }
};

FuseResult RunFuse(const FuseOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
