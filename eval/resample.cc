#include "eval/resample.h"

#include <cmath>

#include "core/bilinear.h"
#include "core/error.h"

namespace dimkit::eval {

RasterF ResampleBilinear(const RasterF& src, const std::array<double, 6>& s,
                         const std::array<double, 6>& t, int width, int height) {
  // Inverse of the source geotransform: world -> source pixel (corner convention).
  const double det = s[1] * s[5] - s[2] * s[4];
  DIMKIT_REQUIRE(std::abs(det) > 1e-30, "prediction geotransform is not invertible");
  RasterF out(width, height, kInvalidDepth);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      // Centre of the target pixel in world coordinates.
      const double X = t[0] + (u + 0.5) * t[1] + (v + 0.5) * t[2];
      const double Y = t[3] + (u + 0.5) * t[4] + (v + 0.5) * t[5];
      const double dx = X - s[0], dy = Y - s[3];
      // Source pixel coordinates with the centre of the top-left pixel at (0, 0).
      const double px = (s[5] * dx - s[2] * dy) / det - 0.5;
      const double py = (-s[4] * dx + s[1] * dy) / det - 0.5;
      const double value = SampleBilinear(src, px, py, BilinearNodata::kValidCorners);
      if (!std::isnan(value)) out.At(u, v) = static_cast<float>(value);
    }
  return out;
}

}  // namespace dimkit::eval
