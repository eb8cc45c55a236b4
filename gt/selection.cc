#include "gt/selection.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dimkit::gt {

SparseDepth SelectClosest(const ProjectedPoints& p, const std::vector<uint8_t>& keep, int w, int h,
                          double pixel_angle, const SelectionOptions& o) {
  o.Check();
  SparseDepth s{DepthMap(w, h, kInvalidDepth), Raster<int32_t>(w, h, -1)};
  std::vector<int64_t> occupied;  // pixels holding a point: the later loops visit only these
  for (size_t i = 0; i < p.Size(); ++i) {
    if (!keep[i]) continue;
    const int u = static_cast<int>(std::lround(p.u[i])), v = static_cast<int>(std::lround(p.v[i]));
    if (!s.value.Contains(u, v)) continue;  // margin points serve the neighbourhoods only
    ++s.candidates;
    int32_t& best = s.index.At(u, v);
    if (best < 0) occupied.push_back(static_cast<int64_t>(v) * w + u);
    if (best < 0 || p.range[i] < p.range[best]) best = static_cast<int32_t>(i);
  }
  auto range_at = [&](int u, int v) {
    const int32_t i = s.index.At(u, v);
    return i < 0 ? std::numeric_limits<float>::infinity() : p.range[i];
  };
  // Front-surface test: a pixel's point is dropped when a point in the window is nearer by more
  // than the tolerance plus what a surface tilted up to max_incidence could explain. Decisions
  // use the ranges before any drop (collected first, applied after).
  const int r = o.window_radius_px;
  const double slope = std::tan(o.max_incidence_deg * M_PI / 180.0);
  std::vector<int64_t> drop;
  for (int64_t pix : occupied) {
    const int u = static_cast<int>(pix % w), v = static_cast<int>(pix / w);
    const float mine = range_at(u, v);
    float nearest = mine;
    int du_best = 0, dv_best = 0;
    for (int dv = -r; dv <= r; ++dv)
      for (int du = -r; du <= r; ++du) {
        const int x = u + du, y = v + dv;
        if (!s.index.Contains(x, y)) continue;
        const float other = range_at(x, y);
        if (other < nearest) { nearest = other; du_best = du; dv_best = dv; }
      }
    const double px = std::hypot(du_best, dv_best);
    const double allowed = o.front_tolerance_m + slope * mine * pixel_angle * px;
    if (mine - nearest > allowed) drop.push_back(pix);
  }
  for (int64_t pix : drop) s.index.Data()[pix] = -1;
  s.behind_front = drop.size();
  for (int64_t pix : occupied) {
    const int32_t i = s.index.Data()[pix];
    if (i < 0) continue;
    s.value.Data()[pix] = p.value[i];
    ++s.selected;
  }
  return s;
}

}  // namespace dimkit::gt
