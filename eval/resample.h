// Resampling of a georeferenced raster onto another grid (DSMs on different grids).
#pragma once

#include <array>

#include "core/raster.h"

namespace dimkit::eval {

// Bilinear, nodata-aware (core/bilinear.h's kValidCorners, and why): a target pixel takes the
// weighted mean of the valid corners among the four around it, NaN when none is valid or the
// point falls outside the source. Geotransforms
// are GDAL's (origin at the corner of the top-left pixel). Rotated transforms are supported.
RasterF ResampleBilinear(const RasterF& source, const std::array<double, 6>& source_transform,
                         const std::array<double, 6>& target_transform, int width, int height);

}  // namespace dimkit::eval
