// Template part of CityGeometry::Cast (the Lidar passes a skip predicate).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

namespace dimkit::sim {

template <typename Skip>
Hit CityGeometry::Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                       double t_max, Skip&& skip) const {
  Hit best;
  best.t = t_max;
  if (primitives_.empty()) return Hit{};
  // Clip the ray to the scene box first: the grid walk then covers only the useful part.
  double t0 = t_min, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-300) {
      if (o[k] < min_[k] || o[k] > max_[k]) return Hit{};
      continue;
    }
    double a = (min_[k] - o[k]) / d[k], b = (max_[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return Hit{};
  }
  // 2-D DDA over the XY grid from t0 to t1.
  const Eigen::Vector3d start = o + d * t0;
  int cx = std::clamp(static_cast<int>((start.x() - min_.x()) / cell_), 0, nx_ - 1);
  int cy = std::clamp(static_cast<int>((start.y() - min_.y()) / cell_), 0, ny_ - 1);
  const int step_x = d.x() > 0 ? 1 : -1, step_y = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double delta_x = std::abs(d.x()) > 1e-300 ? cell_ / std::abs(d.x()) : inf;
  const double delta_y = std::abs(d.y()) > 1e-300 ? cell_ / std::abs(d.y()) : inf;
  auto boundary = [&](int c, int step, double origin_k, double dk, double min_k) {
    if (std::abs(dk) < 1e-300) return inf;
    const double edge = min_k + (c + (step > 0 ? 1 : 0)) * cell_;
    return (edge - origin_k) / dk;
  };
  double next_x = boundary(cx, step_x, o.x(), d.x(), min_.x());
  double next_y = boundary(cy, step_y, o.y(), d.y(), min_.y());
  // Primitives spanning several cells would be tested again in each; the last tested ray id per
  // primitive is not kept (no shared state: Cast is called from many threads), but a tiny
  // per-call list of tested ids removes most repeats.
  uint32_t recent[16];
  int n_recent = 0, recent_pos = 0;
  while (true) {
    const size_t c = static_cast<size_t>(cy) * nx_ + cx;
    for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      const uint32_t id = cell_items_[k];
      bool seen = false;
      for (int r = 0; r < n_recent; ++r) seen |= recent[r] == id;
      if (seen) continue;
      recent[recent_pos] = id;
      recent_pos = (recent_pos + 1) % 16;
      n_recent = std::min(n_recent + 1, 16);
      if (skip(static_cast<int>(id))) continue;
      double t;
      Eigen::Vector3d n;
      if (Intersect(primitives_[id], o, d, t_min, best.t, &t, &n)) {
        best.t = t;
        best.primitive = static_cast<int>(id);
        best.normal = n;
      }
    }
    const double cell_exit = std::min(next_x, next_y);
    if (best.primitive >= 0 && best.t <= cell_exit) break;
    if (cell_exit > t1) break;
    if (next_x < next_y) {
      cx += step_x;
      next_x += delta_x;
      if (cx < 0 || cx >= nx_) break;
    } else {
      cy += step_y;
      next_y += delta_y;
      if (cy < 0 || cy >= ny_) break;
    }
  }
  if (best.primitive < 0) return Hit{};
  best.point = o + d * best.t;
  return best;
}

}  // namespace dimkit::sim
