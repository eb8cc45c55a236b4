#include "sim/geometry.h"

#include <algorithm>

#include <Eigen/Dense>

#include "core/error.h"

namespace dimkit::sim {

bool Primitive::Contains(const Eigen::Vector3d& p, double eps) const {
  for (const HalfSpace& h : planes)
    if (h.n.dot(p) > h.d + eps) return false;
  return true;
}

void Primitive::ComputeBounds(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  // Vertices of a convex polyhedron are intersections of three planes; with the few planes our
  // primitives have (<= 12 + 6 box planes), enumerating triples is cheap and exact.
  std::vector<HalfSpace> all = planes;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[k] = 1;
    all.push_back({e, hi[k]});
    all.push_back({-e, -lo[k]});
  }
  box_min = Eigen::Vector3d::Constant(1e300);
  box_max = Eigen::Vector3d::Constant(-1e300);
  Primitive clipped;
  clipped.planes = all;
  const size_t n = all.size();
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b)
      for (size_t c = b + 1; c < n; ++c) {
        Eigen::Matrix3d A;
        A.row(0) = all[a].n; A.row(1) = all[b].n; A.row(2) = all[c].n;
        if (std::abs(A.determinant()) < 1e-12) continue;
        const Eigen::Vector3d v = A.inverse() * Eigen::Vector3d(all[a].d, all[b].d, all[c].d);
        if (!clipped.Contains(v, 1e-7)) continue;
        box_min = box_min.cwiseMin(v);
        box_max = box_max.cwiseMax(v);
      }
  DIMKIT_CHECK_MSG(box_min.x() <= box_max.x(), "empty primitive");
}

int CityGeometry::Add(Primitive p) {
  primitives_.push_back(std::move(p));
  return static_cast<int>(primitives_.size() - 1);
}

void CityGeometry::Finalize() {
  DIMKIT_CHECK(!primitives_.empty());
  min_ = primitives_[0].box_min;
  max_ = primitives_[0].box_max;
  for (const Primitive& p : primitives_) {
    min_ = min_.cwiseMin(p.box_min);
    max_ = max_.cwiseMax(p.box_max);
  }
  min_ -= Eigen::Vector3d::Constant(1e-6);
  max_ += Eigen::Vector3d::Constant(1e-6);
  nx_ = std::max(1, static_cast<int>(std::ceil((max_.x() - min_.x()) / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((max_.y() - min_.y()) / cell_)));
  std::vector<std::vector<uint32_t>> cells(static_cast<size_t>(nx_) * ny_);
  for (uint32_t i = 0; i < primitives_.size(); ++i) {
    const Primitive& p = primitives_[i];
    const int x0 = std::clamp(static_cast<int>((p.box_min.x() - min_.x()) / cell_), 0, nx_ - 1);
    const int x1 = std::clamp(static_cast<int>((p.box_max.x() - min_.x()) / cell_), 0, nx_ - 1);
    const int y0 = std::clamp(static_cast<int>((p.box_min.y() - min_.y()) / cell_), 0, ny_ - 1);
    const int y1 = std::clamp(static_cast<int>((p.box_max.y() - min_.y()) / cell_), 0, ny_ - 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) cells[static_cast<size_t>(y) * nx_ + x].push_back(i);
  }
  cell_start_.assign(cells.size() + 1, 0);
  cell_items_.clear();
  for (size_t c = 0; c < cells.size(); ++c) {
    cell_start_[c] = static_cast<uint32_t>(cell_items_.size());
    cell_items_.insert(cell_items_.end(), cells[c].begin(), cells[c].end());
  }
  cell_start_.back() = static_cast<uint32_t>(cell_items_.size());
}

bool CityGeometry::Intersect(const Primitive& p, const Eigen::Vector3d& o,
                             const Eigen::Vector3d& d, double t_min, double t_max, double* t,
                             Eigen::Vector3d* normal) {
  double enter = -1e300, exit = 1e300;
  const HalfSpace* enter_plane = nullptr;
  for (const HalfSpace& h : p.planes) {
    const double denom = h.n.dot(d);
    const double dist = h.d - h.n.dot(o);
    if (std::abs(denom) < 1e-15) {
      if (dist < 0) return false;  // parallel and outside
      continue;
    }
    const double s = dist / denom;
    if (denom < 0) {
      if (s > enter) { enter = s; enter_plane = &h; }
    } else {
      exit = std::min(exit, s);
    }
    if (enter > exit) return false;
  }
  // Only front-face hits count: a ray starting inside a primitive does not hit it.
  if (enter_plane == nullptr || enter <= t_min || enter > t_max) return false;
  *t = enter;
  *normal = enter_plane->n;
  return true;
}

bool CityGeometry::Occluded(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                            double t_max) const {
  return Cast(o, d, t_min, t_max).valid();
}

}  // namespace dimkit::sim
