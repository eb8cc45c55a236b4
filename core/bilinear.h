// The one bilinear sampler of a raster, with its nodata rule named at each call. Coordinates are
// pixels with the centre of the top-left pixel at (0, 0) (dimkit's convention); NaN is nodata.
// Two rules, because the two uses need different answers next to a hole:
// - kNanSpreads: the four pixel centres around the point must exist and be valid, else NaN.
//   Heights read from a DEM or a geoid grid (io/dem_io, io/dsm_io): a height next to a void is
//   not known, and inventing one from the other corners would pass it on to every match range
//   and datum conversion that samples there.
// - kValidCorners: the weighted mean of the valid corners among the four, renormalised; NaN when
//   none is valid or the point lies outside the raster's extent (half a pixel beyond the outer
//   centres). Resampling a whole DSM or depth map onto another grid (eval/resample): an
//   isolated void must not erase the four target cells around it, which would remove them from
//   the evaluation for the resampling's sake, not the prediction's.
#pragma once

#include <cmath>

#include "core/raster.h"

namespace dimkit {

enum class BilinearNodata { kNanSpreads, kValidCorners };

inline double SampleBilinear(const RasterF& v, double x, double y, BilinearNodata rule) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  if (rule == BilinearNodata::kNanSpreads) {
    if (x0 < 0 || y0 < 0 || x0 + 1 >= v.Width() || y0 + 1 >= v.Height()) return NAN;
    return (1 - fy) * ((1 - fx) * v.At(x0, y0) + fx * v.At(x0 + 1, y0)) +
           fy * ((1 - fx) * v.At(x0, y0 + 1) + fx * v.At(x0 + 1, y0 + 1));
  }
  if (x < -0.5 || y < -0.5 || x > v.Width() - 0.5 || y > v.Height() - 0.5) return NAN;
  double sum = 0, weight = 0;
  for (int k = 0; k < 4; ++k) {
    const int xi = x0 + (k & 1), yi = y0 + (k >> 1);
    if (!v.Contains(xi, yi)) continue;
    const float val = v.At(xi, yi);
    if (!IsValid(val)) continue;
    const double w = ((k & 1) ? fx : 1 - fx) * ((k >> 1) ? fy : 1 - fy);
    sum += w * val;
    weight += w;
  }
  return weight > 1e-9 ? sum / weight : NAN;
}

}  // namespace dimkit
