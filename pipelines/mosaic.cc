#include "pipelines/mosaic.h"

#include <filesystem>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

void MosaicOptions::Check() const {
  DIMKIT_REQUIRE(!tiles.empty(), "mosaic: expected the tiles of a dimkit match --tile run");
  DIMKIT_REQUIRE(!out.empty(), "--out: required");
}

json MosaicOptions::ToJson() const {
  return {{"tiles", tiles}, {"out", out}, {"blend", matching::ToString(options.blend)}};
}

std::string MosaicResult::Brief() const {
  std::ostringstream s;
  s << "mosaic: " << tiles << " tiles (" << blend << ") -> " << out << ", " << width << " x " << height
    << ", tiles cover " << 100.0 * double(owned) / (double(width) * height) << " % of the image";
  if (overlaps) s << " (" << overlaps << " pixels owned by two tiles: the later one kept)";
  s << "\n";
  return s.str();
}

MosaicResult RunMosaic(const MosaicOptions& a, const Log& /*log*/) {
  a.Check();
  std::vector<RasterF> values;
  std::vector<matching::MosaicTile> tiles;
  std::optional<GeoReference> geo;
  int width = -1, height = -1;
  std::string scene, reference;
  values.reserve(a.tiles.size());
  const std::string sidecar = io::SidecarPath(a.out);
  {
    NamedPaths inputs;
    for (const std::string& p : a.tiles) {
      inputs.emplace_back("tile " + p, p);
      inputs.emplace_back("the sidecar of " + p, io::SidecarPath(p));
    }
    CheckOutputPaths(inputs, {{"--out", a.out}, {"the sidecar of --out", sidecar}});
  }
  json tiles_json = json::array();
  for (const std::string& p : a.tiles) {
    const std::string side = io::SidecarPath(p);
    DIMKIT_REQUIRE(fs::exists(side), side, ": no such file (the sidecar dimkit match writes beside ", p, ")");
    const io::MapSidecar s = io::ReadMapSidecar(side);
    DIMKIT_REQUIRE(s.tile.has_value(), side, ": no 'tile' (is this the sidecar of a dimkit match --tile run?)");
    const auto& t = *s.tile;
    const auto& r = *s.region;
    matching::MosaicTile tile{{t[0], t[1], t[2], t[3], r[0], r[1], r[2], r[3]}, s.tile_margin, nullptr};
    const int w = (*s.image_size)[0], h = (*s.image_size)[1];
    DIMKIT_REQUIRE(tiles.empty() || (s.scene == scene && s.reference == reference), side, ": a tile of reference '",
                   s.scene, " ", s.reference, "', the others are of '", scene, " ", reference,
                   "': tiles of different images do not join");
    scene = s.scene, reference = s.reference;
    DIMKIT_REQUIRE(width < 0 || (w == width && h == height), side, ": tile of a ", w, " x ", h,
                   " image, the others are of ", width, " x ", height);
    width = w, height = h;
    const matching::TileWindow& win = tile.window;
    DIMKIT_REQUIRE(win.rx0 >= 0 && win.ry0 >= 0 && win.rx0 + win.rw <= w && win.ry0 + win.rh <= h &&
                       win.x0 >= win.rx0 && win.y0 >= win.ry0 && win.x0 + win.w <= win.rx0 + win.rw &&
                       win.y0 + win.h <= win.ry0 + win.rh,
                   side, ": its tile and region do not lie in the ", w, " x ", h, " image, the tile in the region");
    values.push_back(io::ReadFloatRaster(p));
    const RasterF& v = values.back();
    DIMKIT_REQUIRE(v.Width() == win.rw && v.Height() == win.rh, p, ": ", v.Width(), " x ", v.Height(),
                   " pixels, its sidecar's region is ", win.rw, " x ", win.rh);
    tile.value = &v;
    if (tiles.empty()) {  // the image's georeferencing, back from the first region's origin
      geo = io::ReadRasterInfo(p).geo;
      if (geo) geo = geo->Shifted(-win.rx0, -win.ry0);
    }
    tiles.push_back(tile);
    tiles_json.push_back({{"path", fs::absolute(p).string()},
                          {"tile", {{"x0", t[0]}, {"y0", t[1]}, {"width", t[2]}, {"height", t[3]}}}});
  }
  matching::Mosaic m = matching::JoinTiles(tiles, width, height, a.options);
  m.value.SetGeo(geo);
  MosaicResult res;
  res.out = a.out;
  res.sidecar = sidecar;
  res.tiles = tiles.size();
  res.width = width, res.height = height;
  res.owned = m.owned, res.overlaps = m.overlaps;
  res.blend = matching::ToString(a.options.blend);
  json j = io::SidecarHeader("mosaic");
  j.update({{"output", fs::absolute(a.out).string()}, {"scene", scene}, {"reference", reference},
            {"image_size", {width, height}}, {"blend", res.blend}, {"tiles", tiles_json},
            {"pixels_owned", m.owned}, {"pixels_owned_twice", m.overlaps}});
  res.sidecar_json = j;
  // The mosaic and its sidecar together or not at all.
  io::OutputSet outputs;
  io::WriteFloatRaster(outputs.File(a.out), m.value);
  io::WriteSidecar(outputs.File(sidecar), j);
  outputs.Commit();
  return res;
}

}  // namespace dimkit::pipelines
