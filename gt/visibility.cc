#include "gt/visibility.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

#include <tbb/parallel_for.h>

#include "gt/knn_grid.h"

namespace dimkit::gt {

bool IsHidden(float d, const std::vector<float>& nr, const std::vector<float>& du,
              const std::vector<float>& dv, const VisibilityOptions& o) {
  // Biasutti's range interval over N_p and p. With the guards on, neighbours behind p by more
  // than gap_m are left out: they cannot hide p, and a third, farther layer (ground beyond a
  // building) stretches dmax - dmin until a hidden facade point scores as visible.
  float dmin = d, dmax = d;
  const float behind_limit = o.guards ? d + static_cast<float>(o.gap_m) : std::numeric_limits<float>::infinity();
  for (float r : nr) {
    if (r > behind_limit) continue;
    dmin = std::min(dmin, r);
    dmax = std::max(dmax, r);
  }
  if (dmax - dmin <= 0) return false;
  const double x = (d - dmin) / double(dmax - dmin);
  const double V = std::exp(-x * x);
  if (V >= o.v_threshold) return false;
  if (!o.guards) return true;
  // (a) Walking down the sorted ranges from d, the first step larger than gap_m ends p's own
  // surface: everything nearer than that step is "in front" of p. (The largest gap would often
  // fall between two front surfaces, roof and facade, and leave a one-sided front group.)
  std::vector<float> below;
  below.reserve(nr.size() + 1);
  for (float r : nr) if (r < d) below.push_back(r);
  if (below.empty()) return false;
  std::sort(below.begin(), below.end(), std::greater<float>());
  float prev = d, split = -std::numeric_limits<float>::infinity();
  for (float r : below) {
    if (prev - r > o.gap_m) { split = r; break; }
    prev = r;
  }
  if (split == -std::numeric_limits<float>::infinity()) return false;
  // (b) The front group (ranges <= split) must surround p.
  std::vector<double> angles;
  for (size_t i = 0; i < nr.size(); ++i)
    if (nr[i] <= split && (du[i] != 0 || dv[i] != 0)) angles.push_back(std::atan2(dv[i], du[i]));
  if (angles.size() < 3) return false;
  std::sort(angles.begin(), angles.end());
  double max_gap = angles.front() + 2 * M_PI - angles.back();
  for (size_t i = 1; i < angles.size(); ++i) max_gap = std::max(max_gap, angles[i] - angles[i - 1]);
  return max_gap < o.surround_deg * M_PI / 180.0;
}

VisibilityResult FilterVisibility(const ProjectedPoints& pts, const VisibilityOptions& o) {
  o.Check();
  const size_t n = pts.Size();
  VisibilityResult res;
  res.keep.assign(n, 1);
  std::vector<uint32_t> active(n);
  std::iota(active.begin(), active.end(), 0u);
  // Points to evaluate in this pass: all in the first, then only those that lost a neighbour.
  std::vector<uint8_t> dirty(n, 1);
  std::vector<float> kth(n, 0);  // squared distance to the k-th neighbour in the last pass
  for (int pass = 0; pass < std::max(1, o.max_iterations) && !active.empty(); ++pass) {
    const auto t0 = std::chrono::steady_clock::now();
    const ImageKnn knn(pts.u, pts.v, active);
    std::vector<uint8_t> removed(n, 0);
    std::vector<uint32_t> todo;
    for (uint32_t i : active) if (dirty[i]) todo.push_back(i);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, todo.size(), 2048), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<uint32_t> nb;
      std::vector<float> d2, nr, du, dv;
      for (size_t t = r.begin(); t < r.end(); ++t) {
        const uint32_t i = todo[t];
        knn.Query(i, o.k, &nb, &d2);
        kth[i] = d2.empty() ? 0 : d2.back();
        nr.resize(nb.size()); du.resize(nb.size()); dv.resize(nb.size());
        for (size_t j = 0; j < nb.size(); ++j) {
          nr[j] = pts.range[nb[j]];
          du[j] = pts.u[nb[j]] - pts.u[i];
          dv[j] = pts.v[nb[j]] - pts.v[i];
        }
        if (IsHidden(pts.range[i], nr, du, dv, o)) removed[i] = 1;
      }
    });
    VisibilityPass p;
    p.evaluated = todo.size();
    std::vector<uint32_t> gone, next;
    for (uint32_t i : active) (removed[i] ? gone : next).push_back(i);
    p.removed = gone.size();
    for (uint32_t i : gone) res.keep[i] = 0;
    p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.passes.push_back(p);
    if (gone.empty() || o.max_iterations == 0) break;
    // A survivor's neighbourhood changed iff a removed point lay within its k-th distance.
    std::fill(dirty.begin(), dirty.end(), 0);
    const ImageKnn removed_grid(pts.u, pts.v, gone);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, next.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<uint32_t> hits;
      for (size_t t = r.begin(); t < r.end(); ++t) {
        const uint32_t i = next[t];
        removed_grid.Radius(pts.u[i], pts.v[i], std::sqrt(kth[i]) * 1.0001f + 1e-6f, &hits);
        dirty[i] = !hits.empty();
      }
    });
    active.swap(next);
  }
  for (uint8_t k : res.keep) (k ? res.kept : res.removed)++;
  return res;
}

}  // namespace dimkit::gt
