// Internal to io/: the value of a georeferenced raster (north-up geotransform t, GDAL's corner
// convention) at a point of its own CRS, bilinear between pixel centres; NaN outside or next to
// nodata (NaN spreads). DEMs and geoid grids are read through it.
#pragma once

#include <array>
#include <cmath>

#include "core/raster.h"

namespace dimkit::io {

inline double SampleAtCentres(const RasterF& v, const std::array<double, 6>& t, double X, double Y) {
  const double c = (X - t[0]) / t[1] - 0.5, r = (Y - t[3]) / t[5] - 0.5;
  const int c0 = static_cast<int>(std::floor(c)), r0 = static_cast<int>(std::floor(r));
  if (c0 < 0 || r0 < 0 || c0 + 1 >= v.Width() || r0 + 1 >= v.Height()) return NAN;
  const double fc = c - c0, fr = r - r0;
  return (1 - fr) * ((1 - fc) * v.At(c0, r0) + fc * v.At(c0 + 1, r0)) +
         fr * ((1 - fc) * v.At(c0, r0 + 1) + fc * v.At(c0 + 1, r0 + 1));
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
