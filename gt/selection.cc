#include "gt/selection.h"

#include <algorithm>
#include <cmath>

namespace dimkit::gt {

SparseDepth SelectClosest(const ProjectedPoints& p, const std::vector<uint8_t>& keep, int w, int h,
                          double pixel_angle, const SelectionOptions& o) {
  o.Check();
  SparseDepth s{DepthMap(w, h, kInvalidDepth), Raster<int32_t>(w, h, -1)};
  RasterF best_range(w, h, std::numeric_limits<float>::infinity());
  for (size_t i = 0; i < p.Size(); ++i) {
    if (!keep[i]) continue;
    const int u = static_cast<int>(std::lround(p.u[i])), v = static_cast<int>(std::lround(p.v[i]));
    if (!s.value.Contains(u, v)) continue;  // margin points serve the neighbourhoods only
    ++s.candidates;
    if (p.range[i] < best_range.At(u, v)) {
      best_range.At(u, v) = p.range[i];
      s.index.At(u, v) = static_cast<int32_t>(i);
    }
  }
  // Front-surface test: a pixel's point is dropped when a point in the window is nearer by more
  // than the tolerance plus what a surface tilted up to max_incidence could explain.
  const int r = o.window_radius_px;
  const double slope = std::tan(o.max_incidence_deg * M_PI / 180.0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const int32_t i = s.index.At(u, v);
      if (i < 0) continue;
      const float mine = best_range.At(u, v);
      float nearest = mine;
      int du_best = 0, dv_best = 0;
      for (int dv = -r; dv <= r; ++dv)
        for (int du = -r; du <= r; ++du) {
          const int x = u + du, y = v + dv;
          if (!best_range.Contains(x, y)) continue;
          if (best_range.At(x, y) < nearest) { nearest = best_range.At(x, y); du_best = du; dv_best = dv; }
        }
      const double px = std::hypot(du_best, dv_best);
      const double allowed = o.front_tolerance_m + slope * mine * pixel_angle * px;
      if (mine - nearest > allowed) {
        s.index.At(u, v) = -1;
        ++s.behind_front;
        continue;
      }
      s.value.At(u, v) = p.value[i];
      ++s.selected;
    }
  return s;
}

}  // namespace dimkit::gt
