#include "matching/noise.h"

#include <cmath>

namespace dimkit::matching {

double EstimateNoiseSigma(const RasterF& g) {
  const int w = g.Width(), h = g.Height();
  double sum = 0;
  int64_t n = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const double r = g.At(x - 1, y - 1) - 2 * g.At(x, y - 1) + g.At(x + 1, y - 1) - 2 * g.At(x - 1, y) +
                       4 * g.At(x, y) - 2 * g.At(x + 1, y) + g.At(x - 1, y + 1) - 2 * g.At(x, y + 1) +
                       g.At(x + 1, y + 1);
      if (!std::isfinite(r)) continue;
      sum += std::abs(r);
      ++n;
    }
  return n ? std::sqrt(M_PI / 2) / 6 * sum / double(n) : 0;
}

}  // namespace dimkit::matching
