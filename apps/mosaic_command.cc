// dimkit mosaic TILE.tif... --out DEPTH.tif [--blend core|feather]
//
// Joins the tiles of `dimkit match --tile` into the whole reference's depth (or height) map,
// from each tile's sidecar (TILE.json: the tile, the region matched, the image size).
#include <algorithm>
#include <filesystem>
#include <ostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/args.h"
#include "core/error.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct Rect {
  int x0 = 0, y0 = 0, w = 0, h = 0;
  bool Contains(int x, int y) const { return x >= x0 && y >= y0 && x < x0 + w && y < y0 + h; }
};

Rect RectOf(const json& j, const std::string& file, const char* key) {
  DIMKIT_REQUIRE(j.contains(key) && j[key].is_object(), file, ": no '", key,
                 "' (is this the sidecar of a dimkit match --tile run?)");
  const json& r = j[key];
  for (const char* f : {"x0", "y0", "width", "height"})
    DIMKIT_REQUIRE(r.contains(f) && r[f].is_number_integer(), file, ": field '", key, ".", f, "': expected an integer");
  return {r["x0"].get<int>(), r["y0"].get<int>(), r["width"].get<int>(), r["height"].get<int>()};
}

struct Tile {
  std::string path;
  Rect tile, region;
  int margin = 0;
  RasterF value;
  std::optional<GeoReference> geo;
};

}  // namespace

void RunMosaic(const MosaicArgs& a, std::ostream& out, std::ostream& /*err*/) {
    DIMKIT_REQUIRE(a.blend == "core" || a.blend == "feather", "--blend: expected core or feather, got '", a.blend,
                   "'");
    std::vector<Tile> tiles;
    int width = -1, height = -1;
    for (const std::string& p : a.tiles) {
      const std::string side = fs::path(p).replace_extension(".json").string();
      DIMKIT_REQUIRE(fs::exists(side), side, ": no such file (the sidecar dimkit match writes beside ", p, ")");
      const json j = io::ReadJsonFile(side);
      Tile t;
      t.path = p;
      t.tile = RectOf(j, side, "tile");
      t.region = RectOf(j, side, "region");
      t.margin = j.value("tile_margin", 0);
      DIMKIT_REQUIRE(j.contains("image_size") && j["image_size"].size() == 2, side, ": no 'image_size'");
      const int w = j["image_size"][0], h = j["image_size"][1];
      DIMKIT_REQUIRE(width < 0 || (w == width && h == height), side, ": tile of a ", w, " x ", h,
                     " image, the others are of ", width, " x ", height);
      width = w, height = h;
      t.value = io::ReadFloatRaster(p);
      DIMKIT_REQUIRE(t.value.Width() == t.region.w && t.value.Height() == t.region.h, p, ": ", t.value.Width(), " x ",
                     t.value.Height(), " pixels, its sidecar's region is ", t.region.w, " x ", t.region.h);
      t.geo = io::ReadRasterInfo(p).geo;
      tiles.push_back(std::move(t));
    }
    RasterF mosaic(width, height, kInvalidDepth);
    int64_t owned = 0, overlaps = 0;
    if (a.blend == "core") {
      Raster<uint8_t> hits(width, height, 0);
      for (const Tile& t : tiles)
        for (int y = t.tile.y0; y < t.tile.y0 + t.tile.h; ++y)
          for (int x = t.tile.x0; x < t.tile.x0 + t.tile.w; ++x) {
            mosaic.At(x, y) = t.value.At(x - t.region.x0, y - t.region.y0);
            overlaps += hits.At(x, y) == 1;
            hits.At(x, y) = 1;
          }
      for (uint8_t h : hits.Vector()) owned += h;
    } else {
      // Weights fall linearly to zero over the margin towards region edges inside the image (at
      // the image's own edges there is no neighbour to blend with).
      RasterF sum(width, height, 0.0f), wsum(width, height, 0.0f);
      Raster<uint8_t> hits(width, height, 0);
      for (const Tile& t : tiles) {
        const double ramp = std::max(1, t.margin);
        for (int y = t.region.y0; y < t.region.y0 + t.region.h; ++y)
          for (int x = t.region.x0; x < t.region.x0 + t.region.w; ++x) {
            if (t.tile.Contains(x, y)) hits.At(x, y) = 1;
            const float v = t.value.At(x - t.region.x0, y - t.region.y0);
            if (!IsValid(v)) continue;
            double w = 1;
            if (t.region.x0 > 0) w = std::min(w, (x - t.region.x0 + 0.5) / ramp);
            if (t.region.y0 > 0) w = std::min(w, (y - t.region.y0 + 0.5) / ramp);
            if (t.region.x0 + t.region.w < width) w = std::min(w, (t.region.x0 + t.region.w - x - 0.5) / ramp);
            if (t.region.y0 + t.region.h < height) w = std::min(w, (t.region.y0 + t.region.h - y - 0.5) / ramp);
            sum.At(x, y) += float(w * v);
            wsum.At(x, y) += float(w);
          }
      }
      for (size_t i = 0; i < mosaic.Size(); ++i)
        if (wsum.Data()[i] > 0) mosaic.Data()[i] = sum.Data()[i] / wsum.Data()[i];
      for (uint8_t h : hits.Vector()) owned += h;
    }
    if (tiles.front().geo)  // back to the image's origin
      mosaic.SetGeo(tiles.front().geo->Shifted(-tiles.front().region.x0, -tiles.front().region.y0));
    io::WriteFloatRaster(a.out, mosaic);
    const double share = 100.0 * double(owned) / (double(width) * height);
    out << "mosaic: " << tiles.size() << " tiles (" << a.blend << ") -> " << a.out << ", " << width << " x "
         << height << ", tiles cover " << share << " % of the image";
    if (overlaps) out << " (" << overlaps << " pixels owned by two tiles: the later one kept)";
    out << "\n";
}

}  // namespace dimkit::apps
