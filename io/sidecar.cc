#include "io/sidecar.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/version.h"
#include "io/scene_io.h"

namespace dimkit::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::array<int, 4> RectOf(const json& j, const std::string& file, const char* key) {
  DIMKIT_REQUIRE(j[key].is_object(), file, ": field '", key, "': expected an object {x0, y0, width, height}");
  const json& r = j[key];
  for (const char* f : {"x0", "y0", "width", "height"})
    DIMKIT_REQUIRE(r.contains(f) && r[f].is_number_integer(), file, ": field '", key, ".", f, "': expected an integer");
  return {r["x0"].get<int>(), r["y0"].get<int>(), r["width"].get<int>(), r["height"].get<int>()};
}

enum class Type { kString, kArray, kObject, kNumber };

struct Required {
  const char* key;
  Type type;
};

// The fields each kind's readers may rely on (io/sidecar.h).
const std::vector<Required>& RequiredFields(const std::string& kind) {
  static const std::map<std::string, std::vector<Required>> kFields = {
      {"match", {{"scene", Type::kString}, {"reference", Type::kString}, {"output", Type::kString},
                 {"queries", Type::kArray}, {"range", Type::kObject}}},
      {"fuse", {{"scene", Type::kString}, {"reference", Type::kString}, {"output", Type::kString},
                {"queries", Type::kArray}, {"range", Type::kObject}}},
      {"stereo", {{"left", Type::kString}, {"right", Type::kString}, {"output", Type::kString},
                  {"disparities", Type::kArray}}},
      {"mosaic", {{"reference", Type::kString}, {"output", Type::kString}, {"image_size", Type::kArray},
                  {"tiles", Type::kArray}}},
      {"dsm", {{"grid", Type::kObject}, {"cells", Type::kObject}, {"points", Type::kObject},
               {"statistic", Type::kString}, {"source", Type::kString}}},
      {"gt", {{"scene", Type::kString}, {"images", Type::kArray}, {"options", Type::kObject}}},
      {"export-pairs", {{"scene", Type::kString}, {"pairs", Type::kArray}, {"candidates", Type::kArray},
                        {"tiles", Type::kNumber}}},
      {"eval", {{"label", Type::kString}, {"metrics", Type::kObject}}},
      {"coregister", {{"rmse_before_px", Type::kNumber}, {"rmse_after_px", Type::kNumber},
                      {"observations", Type::kArray}}},
  };
  return kFields.at(kind);
}

// "" when every required field is there with its type, else what is wrong.
std::string MissingField(const json& j, const std::string& kind) {
  for (const Required& r : RequiredFields(kind)) {
    const char* expected = r.type == Type::kString ? "a string" : r.type == Type::kArray ? "an array"
                           : r.type == Type::kObject ? "an object" : "a number";
    const bool ok = j.contains(r.key) &&
                    (r.type == Type::kString   ? j[r.key].is_string()
                     : r.type == Type::kArray  ? j[r.key].is_array()
                     : r.type == Type::kObject ? j[r.key].is_object()
                                               : j[r.key].is_number());
    if (!ok) return StrCat("field '", r.key, "': expected ", expected, " (a '", kind, "' sidecar holds it)");
  }
  return "";
}

std::string OptionalString(const json& j, const std::string& file, const char* key) {
  if (!j.contains(key) || j[key].is_null()) return "";
  DIMKIT_REQUIRE(j[key].is_string(), file, ": field '", key, "': expected a string");
  return j[key].get<std::string>();
}

}  // namespace

json SidecarHeader(const std::string& command) {
  DIMKIT_CHECK_MSG(std::find(SidecarKinds().begin(), SidecarKinds().end(), command) != SidecarKinds().end(),
                   "no sidecar kind '", command, "'");
  return {{"dimkit", command}, {"version", Version()}};
}

std::string SidecarPath(const std::string& output, const std::string& explicit_path) {
  return explicit_path.empty() ? fs::path(output).replace_extension(".json").string() : explicit_path;
}

json ReadSidecar(const std::string& path, const std::vector<std::string>& kinds) {
  const json j = ReadJsonFile(path);
  DIMKIT_REQUIRE(j.is_object(), path, ": expected a dimkit sidecar (a JSON object)");
  DIMKIT_REQUIRE(j.contains("dimkit") && j["dimkit"].is_string(), path,
                 ": field 'dimkit': expected the command that wrote this sidecar (not a dimkit sidecar?)");
  const std::string kind = j["dimkit"].get<std::string>();
  const std::vector<std::string>& allowed = kinds.empty() ? SidecarKinds() : kinds;
  if (std::find(allowed.begin(), allowed.end(), kind) == allowed.end()) {
    std::string list;
    for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
    throw InputError(StrCat(path, ": field 'dimkit': a sidecar of '", kind, "', expected one of ", list));
  }
  DIMKIT_REQUIRE(j.contains("version") && j["version"].is_string(), path,
                 ": field 'version': expected the dimkit version that wrote it");
  const std::string missing = MissingField(j, kind);
  DIMKIT_REQUIRE(missing.empty(), path, ": ", missing);
  return j;
}

void WriteSidecar(const std::string& path, const json& j) {
  DIMKIT_CHECK_MSG(j.is_object() && j.contains("dimkit") && j["dimkit"].is_string() && j.contains("version"),
                   path, ": a sidecar without its header");
  const std::string kind = j["dimkit"].get<std::string>();
  DIMKIT_CHECK_MSG(std::find(SidecarKinds().begin(), SidecarKinds().end(), kind) != SidecarKinds().end(), path,
                   ": no sidecar kind '", kind, "'");
  const std::string missing = MissingField(j, kind);
  DIMKIT_CHECK_MSG(missing.empty(), path, ": ", missing);
  WriteJsonFile(path, j);
}

MapSidecar ReadMapSidecar(const std::string& path) {
  const json j = ReadSidecar(path, {"match", "fuse", "stereo", "mosaic"});
  MapSidecar s;
  s.path = path;
  s.command = j["dimkit"].get<std::string>();
  s.scene = OptionalString(j, path, "scene");
  s.reference = OptionalString(j, path, "reference");
  if (j.contains("tile") && !j["tile"].is_null()) {
    s.tile = RectOf(j, path, "tile");
    DIMKIT_REQUIRE(j.contains("region"), path, ": field 'region': a tile's sidecar needs the region matched");
    s.region = RectOf(j, path, "region");
  }
  if (j.contains("image_size") && !j["image_size"].is_null()) {
    const json& z = j["image_size"];
    DIMKIT_REQUIRE(z.is_array() && z.size() == 2 && z[0].is_number_integer() && z[1].is_number_integer(), path,
                   ": field 'image_size': expected [width, height] in whole pixels");
    const int64_t w = z[0], h = z[1];
    // Mosaics are allocated at this size: a sidecar claiming 1e8 x 1e8 must not reach the allocator.
    DIMKIT_REQUIRE(w > 0 && h > 0 && w <= 1000000 && h <= 1000000 && w * h <= (int64_t(1) << 32), path,
                   ": field 'image_size': ", w, " x ", h, " is not an image size dimkit writes (at most 1e6 a side "
                   "and 2^32 pixels)");
    s.image_size = std::array<int, 2>{int(w), int(h)};
  }
  if (j.contains("tile_margin")) {
    DIMKIT_REQUIRE(j["tile_margin"].is_number_integer() && j["tile_margin"].get<int64_t>() >= 0, path,
                   ": field 'tile_margin': expected a whole number of pixels >= 0");
    s.tile_margin = j["tile_margin"].get<int>();
  }
  DIMKIT_REQUIRE(!s.tile || s.image_size, path, ": field 'image_size': a tile's sidecar needs the image's size");
  return s;
}

}  // namespace dimkit::io
