// Pictures for reports: signed error maps and hillshaded depth maps.
#pragma once

#include <vector>

#include "core/raster.h"

namespace dimkit::eval {

// RGB (interleaved) of the signed error P - G: blue (P < G, prediction too near / too low) via
// white (0) to red, saturating at +/- range; grey where either is invalid; dark grey where the
// mask (optional) excludes the pixel.
std::vector<uint8_t> ErrorColorMap(const RasterF& pred, const RasterF& gt, const Mask* mask,
                                   double range);

// Grey hillshade of a depth or height map (light from the north-west, 45 degrees up). For depth
// maps, pass depth_is_distance = true: nearer surfaces are treated as higher. `gsd` is the pixel
// footprint in the raster's units. Invalid pixels are black.
Image8 Hillshade(const RasterF& values, double gsd, bool depth_is_distance);

}  // namespace dimkit::eval
