// What `dimkit info` reports of a file, computed from its content (cli.md "Inspection"), as
// JSON: point clouds, rasters, cameras, scene manifests (validated: every file they list is
// opened) and sets of Lidar tiles. InputError naming the file for what does not parse.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/las.h"

namespace dimkit::io {

// Points and bounds from the points; for LAS also the header's fields.
nlohmann::json DescribeCloud(const std::string& path);
// Size, bands, type, driver, nodata, geotransform; for float rasters the valid count, min, max.
nlohmann::json DescribeRaster(const std::string& path);
// A Lidar file's header alone: path, points, point format, compression, header bounds (null for
// formats without a header). *header receives a LAS header when there is one.
nlohmann::json DescribeCloudHeader(const std::string& path, std::optional<LasHeader>* header);
// A scene manifest, validated: every image and camera, Lidar file and GCP file is opened and
// parsed, camera sizes checked against the images, GCP observations against images and points.
nlohmann::json DescribeScene(const std::string& path);
// A camera JSON or a scene manifest, by its content.
nlohmann::json DescribeJsonFile(const std::string& path);
// Lidar tiles: each file's header bounds and count, and their union.
nlohmann::json DescribeTiles(const std::vector<std::string>& files);

}  // namespace dimkit::io
