// dimkit stereo --left L --right R --out DISP.tif --disparities MIN,MAX: a rectified pair
// matched (matching::MatchStereo), its disparity, confidence and sidecar written together.
#pragma once

#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/memory.h"
#include "core/radiometry.h"
#include "matching/options.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct StereoOptions {
  std::string left, right, out, confidence, sidecar;
  std::pair<int, int> disparities{0, 0};  // required
  matching::SimilarityOptions similarity;
  matching::MatchOptions options;
  MemoryLimit memory;
  RadiometryOptions radiometry;  // --radiometry, --band
  void Check() const;
  nlohmann::json ToJson() const;
};

struct StereoResult {
  std::string out, sidecar;
  int width = 0, height = 0, dmin = 0, dmax = 0;
  double valid_percent = 0, seconds = 0;
  nlohmann::json sidecar_json;
  std::string Brief() const;
  nlohmann::json ToJson() const { return sidecar_json; }
};

StereoResult RunStereo(const StereoOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
