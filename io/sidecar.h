// Sidecars: the JSON file every command writes with its outputs, recording what made them
// (docs/formats.md, "Sidecars"). One home for their rules:
// - the header: every sidecar's first two keys, {"dimkit": COMMAND, "version": VERSION};
// - the path rule: the sidecar of OUTPUT.tif is OUTPUT.json unless the command was given one;
// - one strict reader of every kind, which checks the header and each field a reader uses,
//   naming the file, the field and what was expected.
// Commands that read what another wrote (dsm reads match / fuse / mosaic sidecars, mosaic reads
// match --tile ones) go through ReadMapSidecar, so that every reader applies the same checks.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dimkit::io {

// The kinds of sidecar, by the command that writes them ("dimkit" field).
inline const std::vector<std::string>& SidecarKinds() {
  static const std::vector<std::string> kKinds = {"match", "stereo", "fuse",   "mosaic", "dsm",
                                                  "gt",    "export-pairs", "eval", "coregister"};
  return kKinds;
}

// {"dimkit": command, "version": dimkit's version}: the start of every sidecar.
nlohmann::json SidecarHeader(const std::string& command);

// The sidecar of `output`: `explicit_path` when given, else `output` with its extension
// replaced by .json.
std::string SidecarPath(const std::string& output, const std::string& explicit_path = "");

// Writes sidecar `j` to `path` (a temporary of the command's OutputSet). An internal error
// (DIMKIT_CHECK) unless it starts with SidecarHeader and holds the fields its kind's reader
// requires: what one command writes, another can read.
void WriteSidecar(const std::string& path, const nlohmann::json& j);

// Reads a sidecar and checks it: a JSON object whose "dimkit" is one of `kinds` (any kind when
// empty), whose "version" is a string, and which holds its kind's fields with their types:
//   match, fuse    scene, reference, output (strings), queries (array), range (object)
//   stereo         left, right, output (strings), disparities (array)
//   mosaic         reference, output (strings), image_size, tiles (arrays)
//   dsm            grid, cells, points (objects), statistic, source (strings)
//   gt             scene (string), images (array), options (object)
//   export-pairs   scene (string), pairs, candidates (arrays), tiles (number)
//   eval           label (string), metrics (object)
//   coregister     rmse_before_px, rmse_after_px (numbers), observations (array)
// InputError naming the file, the field and what was expected otherwise.
nlohmann::json ReadSidecar(const std::string& path, const std::vector<std::string>& kinds = {});

// What a depth, height or disparity map's sidecar tells the commands that read the map.
struct MapSidecar {
  std::string path;     // the sidecar file
  std::string command;  // match, fuse, stereo or mosaic
  std::string scene;    // the scene manifest of the map's reference ("" for stereo)
  std::string reference;  // the reference image's id ("" for stereo)
  // match --tile only: the tile kept and the region matched ({x0, y0, width, height}), the
  // reference image's size and the margin.
  std::optional<std::array<int, 4>> tile, region;
  std::optional<std::array<int, 2>> image_size;
  int tile_margin = 0;
};

// Reads the sidecar at `path` strictly: header, then each field above with its type (a tile
// needs its region and image size, at most 1e6 px a side and 2^32 pixels).
MapSidecar ReadMapSidecar(const std::string& path);

}  // namespace dimkit::io
