// dimkit coregister SCENE.json --out CORRECTED.json [--report DIR]: the scene's cameras
// co-registered to the Lidar's frame (gt/coregister.h: GCPs, or tie points between RPC images,
// with a DEM as an optional height prior); the corrected manifest, its cameras in
// <stem>_cameras/ beside it and the report written together.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/radiometry.h"
#include "gt/coregister.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct CoregisterOptions {
  std::string scene, out;
  std::string report;            // folder of coregister.json and coregister.md; "" = none
  gt::CoregisterOptions options;
  RadiometryOptions radiometry;  // --radiometry, --band
  std::string dem, dem_geoid;    // --dem, --dem-geoid
  void Check() const;
  nlohmann::json ToJson() const;
};

struct CoregisterResult {
  std::string out;           // the corrected manifest (absolute)
  gt::CoregisterReport report;
  int flagged = 0;           // observations flagged as outliers
  std::string Brief() const; // per pair and image, then the RMSE line
  nlohmann::json ToJson() const { return report.ToJson(); }
};

CoregisterResult RunCoregister(const CoregisterOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
