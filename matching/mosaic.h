// Joining the tiles of a tiled match (`dimkit mosaic`): each tile's values over its region,
// placed in the whole reference's grid, either from the tile that owns each pixel or feathered
// over the margins.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/raster.h"
#include "matching/options.h"
#include "matching/plan.h"

namespace dimkit::matching {

struct MosaicOptions {
  Blend blend = Blend::kCore;
};

struct MosaicTile {
  TileWindow window;       // the tile and the region matched (AlignTile)
  int margin = 0;          // the tile's --tile-margin: the feathering ramp, px
  const RasterF* value;    // the region's values (rw x rh)
};

struct Mosaic {
  RasterF value;           // width x height, NaN where no tile has a value
  int64_t owned = 0;       // pixels inside some tile
  int64_t overlaps = 0;    // pixels owned by two tiles (core: the later one is kept)
};

Mosaic JoinTiles(const std::vector<MosaicTile>& tiles, int width, int height, const MosaicOptions& options);

}  // namespace dimkit::matching
