#include "eval/masks.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dimkit::eval {

Mask DiscontinuityMask(const RasterF& g, double jump, int radius) {
  const int w = g.Width(), h = g.Height();
  Mask seed(w, h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float a = g.At(u, v);
      if (!IsValid(a)) continue;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int x = u + du[k], y = v + dv[k];
        if (!g.Contains(x, y)) continue;
        const float b = g.At(x, y);
        if (!IsValid(b) || std::abs(a - b) > jump) { seed.At(u, v) = 255; break; }
      }
    }
  // Separable dilation (max filter), rows then columns.
  Mask tmp(w, h, 0), out(w, h, 0);
  for (int v = 0; v < h; ++v) {
    int last = -1000000;
    for (int u = 0; u < w; ++u) if (seed.At(u, v)) last = u, tmp.At(u, v) = 255; else if (u - last <= radius) tmp.At(u, v) = 255;
    last = 1000000;
    for (int u = w - 1; u >= 0; --u) if (seed.At(u, v)) last = u; else if (last - u <= radius) tmp.At(u, v) = 255;
  }
  for (int u = 0; u < w; ++u) {
    int last = -1000000;
    for (int v = 0; v < h; ++v) if (tmp.At(u, v)) last = v, out.At(u, v) = 255; else if (v - last <= radius) out.At(u, v) = 255;
    last = 1000000;
    for (int v = h - 1; v >= 0; --v) if (tmp.At(u, v)) last = v; else if (last - v <= radius) out.At(u, v) = 255;
  }
  return out;
}

Mask TexturelessMask(const RasterF& im, int half, double max_std) {
  const int w = im.Width(), h = im.Height();
  // Summed-area tables of x and x^2 (double: 4000 x 3000 x 65535^2 overflows float).
  std::vector<double> s((w + 1) * static_cast<size_t>(h + 1), 0), s2(s.size(), 0);
  auto at = [&](std::vector<double>& t, int x, int y) -> double& { return t[static_cast<size_t>(y) * (w + 1) + x]; };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double x = IsValid(im.At(u, v)) ? im.At(u, v) : 0;
      at(s, u + 1, v + 1) = x + at(s, u, v + 1) + at(s, u + 1, v) - at(s, u, v);
      at(s2, u + 1, v + 1) = x * x + at(s2, u, v + 1) + at(s2, u + 1, v) - at(s2, u, v);
    }
  Mask out(w, h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const int x0 = std::max(0, u - half), x1 = std::min(w, u + half + 1);
      const int y0 = std::max(0, v - half), y1 = std::min(h, v + half + 1);
      const double n = static_cast<double>(x1 - x0) * (y1 - y0);
      const double sum = at(s, x1, y1) - at(s, x0, y1) - at(s, x1, y0) + at(s, x0, y0);
      const double sum2 = at(s2, x1, y1) - at(s2, x0, y1) - at(s2, x1, y0) + at(s2, x0, y0);
      const double var = std::max(0.0, sum2 / n - (sum / n) * (sum / n));
      if (std::sqrt(var) < max_std) out.At(u, v) = 255;
    }
  return out;
}

Mask Complement(const Mask& m) {
  Mask out(m.Width(), m.Height());
  for (size_t i = 0; i < m.Size(); ++i) out.Data()[i] = m.Data()[i] ? 0 : 255;
  return out;
}

}  // namespace dimkit::eval
