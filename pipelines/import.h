// dimkit import colmap MODEL_DIR | micmac ORI_DIR | metashape CAMERAS.xml --images DIR
// --out SCENE.json: orientations from other tools as a dimkit scene. One camera JSON per image
// (beside the manifest, in cameras/), the manifest naming the images found in --images,
// optionally the Lidar and CRS of the block, and (COLMAP) the sparse points as tie points. The
// readers and each tool's conventions (COLMAP's half pixel, MicMac's <Verif>, Metashape's chunk
// transform) are io/'s; here: which images are kept, their ids, and the staged write.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipelines/log.h"

namespace dimkit::pipelines {

struct ImportOptions {
  std::string tool;    // colmap | micmac | metashape (the sub-subcommand given)
  std::string source;  // COLMAP model folder, MicMac Ori- folder, Metashape cameras XML
  std::string images;  // the folder the orientations' image names are looked up in
  std::string out;     // the scene manifest to write
  std::string transform;  // 16 numbers (or a file of them): a similarity into the world frame
  std::string crs, name;
  std::vector<std::string> lidar;
  bool tie_points = false;  // COLMAP: its sparse points as tie points
  bool strict = false;  // refuse orientations whose image is not in --images (default: skip, list)
  void Check() const;
  nlohmann::json ToJson() const;
};

struct ImportResult {
  std::string out;
  size_t images = 0;
  std::vector<std::string> lines;  // what was written, checked and skipped, a line each
  std::string Brief() const;
  nlohmann::json ToJson() const { return {{"out", out}, {"images", images}, {"notes", lines}}; }
};

ImportResult RunImport(const ImportOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
