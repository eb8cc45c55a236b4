// The exact DSM of a synthetic scene: the highest surface (roofs, tree crowns, cars, terrain)
// at each cell centre of a map grid, by a vertical ray into the city's geometry. What a DSM
// made from the scene's Lidar or from matched depth maps is measured against.
#pragma once

#include "core/map_grid.h"
#include "core/raster.h"
#include "sim/synth_options.h"

namespace dimkit::sim {

// Heights in the world frame (local + Origin(options)); NaN where the ray meets nothing (off
// the modelled city). Georeferenced with the grid.
RasterF TrueDsm(const SynthOptions& options, const MapGrid& grid);

// The grid over the whole synthetic city at `resolution`, in the scene's CRS.
MapGrid CityGrid(const SynthOptions& options, double resolution);

}  // namespace dimkit::sim
