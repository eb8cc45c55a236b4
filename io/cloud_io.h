// Point cloud files of every kind dimkit reads, behind one PointStream.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/point_cloud.h"

namespace dimkit::io {

enum class CloudFormat { kLas, kPly, kPcd, kXyz };

// From the extension (case-insensitive): .las and .laz (decoded by io/laz.h), .ply, .pcd,
// .xyz/.txt; anything else is an InputError listing what is accepted.
CloudFormat CloudFormatOf(const std::string& path);

// Opens a point cloud file as a stream. LAS and XYZ stream from disk; PLY and PCD are loaded by
// PCL first (PCL has no streaming reader), keeping double coordinates when the file has them.
std::unique_ptr<PointStream> OpenPointStream(const std::string& path);

// Several files as one stream, in order (a scene's Lidar tiles). Every file is checked (and its
// header read) up front, so a missing tile fails before any work is done.
std::unique_ptr<PointStream> OpenPointStreams(const std::vector<std::string>& paths);

// What a file's header states, without reading a point: for LAS/LAZ the bounds (min x, y, z,
// max x, y, z) and the count; nothing for formats without such a header (PLY, PCD, XYZ).
struct CloudHeader {
  std::optional<std::array<double, 6>> bounds;
  int64_t points = -1;  // -1 when unknown
};
CloudHeader ReadCloudHeader(const std::string& path);

// Point cloud files in a folder (.las .laz .ply .pcd .xyz, not recursive), sorted.
std::vector<std::string> CloudFilesIn(const std::string& folder);

// Reads a whole cloud into memory.
PointCloud ReadPointCloud(const std::string& path);

// Writes a cloud by extension: LAS 1.4 format 6, binary PLY / PCD with double x, y, z (PCL),
// or ASCII XYZ with millimetre precision.
void WritePointCloud(const std::string& path, const PointCloud& cloud);

// PLY and PCD through PCL, in the module io/pcl_module.h loads on first use.
PointCloud ReadPclCloud(const std::string& path, CloudFormat format);
void WritePclCloud(const std::string& path, const PointCloud& cloud, CloudFormat format);

}  // namespace dimkit::io
