// Internal to io/: the value of a georeferenced raster (north-up geotransform t, GDAL's corner
// convention) at a point of its own CRS, bilinear between pixel centres; NaN outside or next to
// nodata (core/bilinear.h's kNanSpreads, and why). DEMs and geoid grids are read through it.
#pragma once

#include <array>
#include <cmath>

#include "core/bilinear.h"
#include "core/raster.h"

namespace dimkit::io {

inline double SampleAtCentres(const RasterF& v, const std::array<double, 6>& t, double X, double Y) {
  return SampleBilinear(v, (X - t[0]) / t[1] - 0.5, (Y - t[3]) / t[5] - 0.5, BilinearNodata::kNanSpreads);
}

// The same, for grids in longitude / latitude that may run 0..360 (geoid grids do): where X
// falls outside, the other longitude is tried.
inline double SampleAtCentresWrapped(const RasterF& v, const std::array<double, 6>& t, double X, double Y,
                                     bool geographic) {
  double s = SampleAtCentres(v, t, X, Y);
  if (std::isnan(s) && geographic) s = SampleAtCentres(v, t, X + (X < 0 ? 360 : -360), Y);
  return s;
}

}  // namespace dimkit::io
