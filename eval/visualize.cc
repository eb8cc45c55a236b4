#include "eval/visualize.h"

#include <algorithm>
#include <cmath>

namespace dimkit::eval {

std::vector<uint8_t> ErrorColorMap(const RasterF& pred, const RasterF& gt, const Mask* mask,
                                   double range) {
  std::vector<uint8_t> rgb(gt.Size() * 3);
  for (size_t i = 0; i < gt.Size(); ++i) {
    uint8_t* c = rgb.data() + 3 * i;
    const float p = pred.Data()[i], g = gt.Data()[i];
    if (mask && mask->Data()[i] == 0) { c[0] = c[1] = c[2] = 60; continue; }
    if (!IsValid(p) || !IsValid(g)) { c[0] = c[1] = c[2] = 128; continue; }
    const double t = std::clamp((p - g) / range, -1.0, 1.0);
    // Blue (33, 102, 172) <- white -> red (178, 24, 43), as in ColorBrewer's RdBu.
    const double a = std::abs(t);
    const double r = t < 0 ? 255 + a * (33 - 255) : 255 + a * (178 - 255);
    const double gg = t < 0 ? 255 + a * (102 - 255) : 255 + a * (24 - 255);
    const double b = t < 0 ? 255 + a * (172 - 255) : 255 + a * (43 - 255);
    c[0] = static_cast<uint8_t>(std::lround(r));
    c[1] = static_cast<uint8_t>(std::lround(gg));
    c[2] = static_cast<uint8_t>(std::lround(b));
  }
  return rgb;
}

Image8 Hillshade(const RasterF& z, double gsd, bool depth_is_distance) {
  const int w = z.Width(), h = z.Height();
  Image8 out(w, h, 0);
  const double sign = depth_is_distance ? -1 : 1;
  const double az = 315 * M_PI / 180, alt = 45 * M_PI / 180;
  const double lx = std::sin(az) * std::cos(alt), ly = std::cos(az) * std::cos(alt), lz = std::sin(alt);
  auto val = [&](int u, int v, float fallback) {
    u = std::clamp(u, 0, w - 1);
    v = std::clamp(v, 0, h - 1);
    const float x = z.At(u, v);
    return IsValid(x) ? x : fallback;
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float c = z.At(u, v);
      if (!IsValid(c)) continue;
      const double dzdx = sign * (val(u + 1, v, c) - val(u - 1, v, c)) / (2 * gsd);
      // Rows go down (south): north is -v.
      const double dzdy = sign * (val(u, v - 1, c) - val(u, v + 1, c)) / (2 * gsd);
      const double nx = -dzdx, ny = -dzdy, nz = 1;
      const double shade = (nx * lx + ny * ly + nz * lz) / std::sqrt(nx * nx + ny * ny + nz * nz);
      out.At(u, v) = static_cast<uint8_t>(std::clamp(30 + 225 * shade, 0.0, 255.0));
    }
  return out;
}

}  // namespace dimkit::eval
