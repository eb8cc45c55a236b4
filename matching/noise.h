// Image noise: Immerkaer's estimate (Fast noise variance estimation, CVIU 1996), the mean
// absolute response to the 3 x 3 operator [1 -2 1; -2 4 -2; 1 -2 1] (which cancels any locally
// linear image), sqrt(pi / 2) / 6 times it. On the 0-255 grey scale the matcher sees.
#pragma once

#include "core/raster.h"

namespace dimkit::matching {

// NaN pixels and their neighbours are skipped; 0 for images smaller than 3 x 3.
double EstimateNoiseSigma(const RasterF& grey);

}  // namespace dimkit::matching
