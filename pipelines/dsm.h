// dimkit dsm MAP... | --lidar FILE... --out DSM.tif: depth / height maps lifted through their
// cameras, or Lidar returns, rasterised on a north-up map grid (eval/dsm.h does the work; the
// grid, the CRS transform and the tiles read are chosen here). docs/dsm.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipelines/log.h"

namespace dimkit::pipelines {

struct DsmOptions {
  std::vector<std::string> maps;   // depth / height maps of match, fuse, mosaic (each with its sidecar)
  std::vector<std::string> lidar;  // --lidar FILE... (or folders of tiles)
  std::string out;
  std::string count_out, spread_out;  // optional rasters: contributions per cell, their spread
  std::string like;                   // take the whole grid from this raster
  std::string crs;                    // the grid's CRS (default: the maps' scene CRS, or --lidar-crs)
  std::string lidar_crs;              // the Lidar's CRS (default: the grid's)
  std::string scene, ref;             // the maps' scene and image, when no sidecar names them
  std::optional<double> resolution;   // cell size in the grid's units; required without --like
  std::vector<double> bounds;         // min_x, min_y, max_x, max_y
  std::string statistic;              // default: median for maps, max for the Lidar
  std::vector<int> classes;
  std::string returns = "any";
  bool keep_noise = false;
  int fill = 0;                       // largest hole filled, cells (0 = none)
  void Check() const;
  nlohmann::json ToJson() const;
};

struct DsmResult {
  std::string out, sidecar;
  int width = 0, height = 0;
  double resolution = 0;
  std::string crs, statistic;
  int64_t valid = 0, filled = 0;
  uint64_t inside = 0, seen = 0;
  double seconds = 0;
  nlohmann::json sidecar_json;
  std::string Brief() const;
  nlohmann::json ToJson() const { return sidecar_json; }
};

DsmResult RunDsm(const DsmOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
