// Masks derived from the ground truth (and the reference image), for `eval --auto-masks`.
#pragma once

#include "core/raster.h"

namespace dimkit::eval {

// The masks `eval --auto-masks` derives.
struct AutoMaskOptions {
  double disc_threshold = 0;   // GT jump that makes a discontinuity, the GT's units; 0 = 5 x gsd
  int disc_radius = 3;         // dilation of the discontinuity band, pixels
  double textureless_std = 4;  // grey-level std below which a 9 x 9 window is textureless
};

// 255 within `radius` pixels (Chebyshev) of a GT jump: |G(p) - G(q)| > jump for a 4-neighbour
// q, or a valid pixel next to an invalid one. Units are the GT's (metres, disparities).
Mask DiscontinuityMask(const RasterF& gt, double jump, int radius);

// 255 where the reference image's standard deviation over a (2 half + 1)^2 window is below
// `max_std` grey levels: areas where no matcher can do better than guess.
Mask TexturelessMask(const RasterF& image, int half, double max_std);

// 255 where `m` is 0 (complement), for "everything but" masks.
Mask Complement(const Mask& m);

}  // namespace dimkit::eval
