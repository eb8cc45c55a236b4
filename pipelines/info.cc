#include "pipelines/info.h"

#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/describe.h"

namespace dimkit::pipelines {
namespace {
using nlohmann::json;

void PrintText(const json& j, std::ostream& out, const std::string& indent = "") {
  for (auto it = j.begin(); it != j.end(); ++it) {
    out << indent << it.key() << ": ";
    if (it->is_object()) {
      out << "\n";
      PrintText(*it, out, indent + "  ");
    } else if (it->is_array() && !it->empty() && it->front().is_object()) {
      // A list of records (images, Lidar files): one line each.
      out << it->size() << "\n";
      for (const json& e : *it) {
        out << indent << "  -";
        for (auto f = e.begin(); f != e.end(); ++f)
          out << " " << f.key() << "=" << (f->is_string() ? f->get<std::string>() : f->dump());
        out << "\n";
      }
    } else if (it->is_string()) {
      out << it->get<std::string>() << "\n";
    } else {
      out << it->dump() << "\n";
    }
  }
}

}  // namespace

void InfoOptions::Check() const { DIMKIT_REQUIRE(!paths.empty(), "info: expected a file or folder"); }

std::string InfoResult::Brief() const {
  if (as_json) return description.dump(2) + "\n";
  std::ostringstream s;
  PrintText(description, s);
  return s.str();
}

InfoResult RunInfo(const InfoOptions& a, const Log& /*log*/) {
  a.Check();
  const std::string& path = a.paths.front();
  DIMKIT_REQUIRE(std::filesystem::exists(path), path, ": no such file");
  const std::string ext = io::LowerExtension(path);
  json j;
  if (a.paths.size() > 1 || std::filesystem::is_directory(path)) {
    const std::vector<std::string> files = a.paths.size() > 1 ? a.paths : io::CloudFilesIn(path);
    DIMKIT_REQUIRE(!files.empty(), path, ": no point cloud files (.las .laz .ply .pcd .xyz) in this folder");
    j = io::DescribeTiles(files);
  } else if (ext == ".json") {
    j = io::DescribeJsonFile(path);
  } else if (ext == ".las" || ext == ".laz" || ext == ".ply" || ext == ".pcd" || ext == ".xyz") {
    j = io::DescribeCloud(path);
    j["kind"] = "point_cloud";
  } else {
    j = io::DescribeRaster(path);
    j["kind"] = "raster";
  }
  j["path"] = path;
  return {j, a.json};
}

}  // namespace dimkit::pipelines
