#include "io/describe.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::io {
using nlohmann::json;

json DescribeCloud(const std::string& path) {
  json j;
  auto stream = OpenPointStream(path);
  if (auto* las = dynamic_cast<LasReader*>(stream.get())) {
    const LasHeader& h = las->Header();
    j["las_version"] = StrCat(int(h.version_major), ".", int(h.version_minor));
    j["point_format"] = h.point_format;
    j["record_length"] = h.record_length;
    j["header_points"] = h.point_count;
    j["header_bounds"] = {h.min[0], h.min[1], h.min[2], h.max[0], h.max[1], h.max[2]};
    j["scale"] = h.scale;
    j["offset"] = h.offset;
    j["software"] = h.generating_software;
  }
  const CloudSummary s = Summarise(stream.get());
  j["format"] = LowerExtension(path).substr(1);
  j["points"] = s.points;
  j["bounds"] = {s.min[0], s.min[1], s.min[2], s.max[0], s.max[1], s.max[2]};
  return j;
}

json DescribeRaster(const std::string& path) {
  const RasterInfo info = ReadRasterInfo(path);
  json j;
  j["width"] = info.width;
  j["height"] = info.height;
  j["bands"] = info.bands;
  j["type"] = info.type;
  j["driver"] = info.driver;
  if (info.has_palette) j["palette"] = true;
  if (info.nodata) j["nodata"] = std::isnan(*info.nodata) ? json("nan") : json(*info.nodata);
  if (info.geo) j["geotransform"] = info.geo->transform;
  if (info.IsFloat()) {
    const RasterF r = ReadFloatRaster(path);
    uint64_t valid = 0;
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (float v : r.Vector()) {
      if (!IsValid(v)) continue;
      ++valid;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    j["valid"] = valid;
    j["min"] = valid ? json(lo) : json(nullptr);
    j["max"] = valid ? json(hi) : json(nullptr);
  }
  if (!info.IsFloat() || info.bands > 1) {
    // What matching would see of an image: the grey range of --radiometry auto.
    try {
      j["grey_range"] = GreyRangeJson(ReadGreyRange(path, {}));
    } catch (const InputError& e) {
      j["grey_range"] = StrCat("none: ", e.what());
    }
  }
  return j;
}

// A point cloud file as its header describes it (points, format, bounds), without reading a
// point: opening parses the header (LAS/LAZ: the VLRs and the chunk table too). Files without a
// header (PLY/PCD/XYZ) get null bounds.
json DescribeCloudHeader(const std::string& f, std::optional<LasHeader>* header) {
  json e = {{"path", f}};
  auto stream = OpenPointStream(f);
  if (auto* las = dynamic_cast<LasReader*>(stream.get())) {
    const LasHeader& h = las->Header();
    e["points"] = h.point_count;
    e["point_format"] = h.point_format;
    e["compressed"] = h.compressed;
    e["header_bounds"] = {h.min[0], h.min[1], h.min[2], h.max[0], h.max[1], h.max[2]};
    if (header) *header = h;
  } else {
    if (stream->ExpectedCount() >= 0) e["points"] = stream->ExpectedCount();
    e["header_bounds"] = nullptr;  // dimkit gt always reads such a file
  }
  return e;
}

// A scene manifest, validated: every image and camera, Lidar file and GCP file is opened and
// parsed (the first that fails is the InputError, naming the file), camera sizes are checked
// against the images, and GCP observations against the images and the ground points.
json DescribeScene(const std::string& path) {
  const Scene s = ReadScene(path);
  json j;
  j["kind"] = "scene";
  j["name"] = s.name;
  j["crs"] = s.crs.empty() ? json(nullptr) : json(s.crs);
  j["gsd"] = s.gsd ? json(*s.gsd) : json(nullptr);
  j["images"] = json::array();
  for (const SceneImage& im : s.images) {
    DIMKIT_REQUIRE(std::filesystem::exists(im.image_path), path, ": image '", im.id, "': ", im.image_path,
                   ": no such file");
    DIMKIT_REQUIRE(std::filesystem::exists(im.camera_path), path, ": image '", im.id, "': camera ", im.camera_path,
                   ": no such file");
    const auto camera = ReadImageCamera(im, s.crs);
    const RasterInfo raster = ReadRasterInfo(im.image_path);
    j["images"].push_back({{"id", im.id},
                           {"image", im.image_path},
                           {"camera", im.camera_path},
                           {"model", dynamic_cast<const PinholeCamera*>(camera.get()) ? "pinhole" : "rpc"},
                           {"width", raster.width},
                           {"height", raster.height},
                           {"bands", raster.bands},
                           {"type", raster.type}});
  }
  j["lidar"] = json::array();
  uint64_t total = 0;
  for (const std::string& f : s.lidar) {
    DIMKIT_REQUIRE(std::filesystem::exists(f), path, ": lidar file ", f, ": no such file");
    const json e = DescribeCloudHeader(f, nullptr);
    total += e.value("points", uint64_t(0));
    j["lidar"].push_back(e);
  }
  j["lidar_points"] = total;
  j["gcp"] = nullptr;
  if (!s.gcp_ground.empty()) {
    const std::vector<GroundPoint> ground = ReadGroundPoints(s.gcp_ground);
    const std::vector<GcpObservation> obs = ReadObservations(s.gcp_observations);
    std::set<std::string> ids;
    for (const GroundPoint& g : ground) ids.insert(g.id);
    for (const GcpObservation& o : obs) {
      DIMKIT_REQUIRE(s.FindImage(o.image) >= 0, s.gcp_observations, ": observation of '", o.id, "' in image '",
                     o.image, "', which the scene does not list");
      DIMKIT_REQUIRE(ids.count(o.id), s.gcp_observations, ": observation of '", o.id,
                     "', which is not in the ground points ", s.gcp_ground);
    }
    j["gcp"] = {{"ground", s.gcp_ground}, {"observations", s.gcp_observations}, {"points", ground.size()},
                {"observed", obs.size()}};
  }
  j["valid"] = true;
  return j;
}

json DescribeJsonFile(const std::string& path) {
  const json raw = ReadJsonFile(path);
  DIMKIT_REQUIRE(raw.is_object() && (raw.contains("model") || raw.contains("images")), path,
                 ": neither a camera (no 'model') nor a scene manifest (no 'images')");
  json j;
  if (raw.contains("images")) return DescribeScene(path);
  if (raw["model"] == "rpc") {
    // Validates the file fully but needs no CRS: the camera itself is not built.
    const json& r = raw;
    DIMKIT_REQUIRE(r.contains("rpc") && r["rpc"].is_string(), path,
                   ": field 'rpc': expected a path string");
    const RpcCoefficients c = ReadRpcCoefficients(ResolvePath(path, r["rpc"]));
    j["kind"] = "camera";
    j["model"] = "rpc";
    j["width"] = r.value("width", 0);
    j["height"] = r.value("height", 0);
    j["center_lon_lat_h"] = {c.long_off, c.lat_off, c.height_off};
    return j;
  }
  const auto cam = ReadCamera(path);
  const auto* p = dynamic_cast<const PinholeCamera*>(cam.get());
  j = PinholeToJson(*p);
  j["kind"] = "camera";
  return j;
}

// Lidar tiles (a folder of them, or several files): each file's header bounds and count, read
// from the headers alone, and their union.
json DescribeTiles(const std::vector<std::string>& files) {
  json j;
  j["kind"] = "tiles";
  j["tiles"] = json::array();
  uint64_t total = 0;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  bool any = false;
  for (const std::string& f : files) {
    DIMKIT_REQUIRE(std::filesystem::exists(f), f, ": no such file");
    std::optional<LasHeader> h;
    const json e = DescribeCloudHeader(f, &h);
    total += e.value("points", uint64_t(0));
    if (h) {
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], h->min[k]), hi[k] = std::max(hi[k], h->max[k]);
      any = true;
    }
    j["tiles"].push_back(e);
  }
  j["files"] = files.size();
  j["points"] = total;
  j["bounds"] = any ? json{lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]} : json(nullptr);
  return j;
}

}  // namespace dimkit::io
