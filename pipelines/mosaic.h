// dimkit mosaic TILE.tif... --out DEPTH.tif [--blend core|feather]: the tiles of
// `dimkit match --tile` joined into the whole reference's depth (or height) map, from each
// tile's sidecar (io/sidecar.h: the tile, the region matched, the image size); the join itself
// is matching::JoinTiles. The mosaic's own sidecar names the scene and reference again, so that
// `dimkit dsm` lifts a mosaic as it lifts a whole match.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "matching/mosaic.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct MosaicOptions {
  std::vector<std::string> tiles;  // the tiles' rasters, each with its sidecar beside it
  std::string out;
  matching::MosaicOptions options;
  void Check() const;
  nlohmann::json ToJson() const;
};

struct MosaicResult {
  std::string out, sidecar;
  size_t tiles = 0;
  int width = 0, height = 0;
  int64_t owned = 0, overlaps = 0;
  std::string blend;
  nlohmann::json sidecar_json;
  std::string Brief() const;
  nlohmann::json ToJson() const { return sidecar_json; }
};

MosaicResult RunMosaic(const MosaicOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
