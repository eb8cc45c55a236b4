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
  // Nothing nearer than d - gap_m: nothing can hide p. Most points of any surface end here, so
  // this test comes first (it changes no decision: guard (a) below would fail too).
  if (o.guards) {
    bool front = false;
    for (float r : nr) front |= r < d - static_cast<float>(o.gap_m);
    if (!front) return false;
  }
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
  thread_local std::vector<float> below;
  thread_local std::vector<double> angles;
  below.clear();
  for (float r : nr) if (r < d) below.push_back(r);
  std::sort(below.begin(), below.end(), std::greater<float>());
  float prev = d, split = -std::numeric_limits<float>::infinity();
  for (float r : below) {
    if (prev - r > o.gap_m) { split = r; break; }
    prev = r;
  }
  if (split == -std::numeric_limits<float>::infinity()) return false;
  // (b) The front group (ranges <= split) must surround p.
  angles.clear();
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
  // Work on the points permuted into grid-cell order: image-plane neighbours are then also
  // neighbours in memory (in input order every neighbour's u, v, range would be a cache miss).
  std::vector<uint32_t> order;
  {
    const ImageKnn sorter(pts.u, pts.v, {});
    order = sorter.CellOrder();
  }
  std::vector<float> pu(n), pv(n), prange(n);
  for (size_t k = 0; k < n; ++k) { pu[k] = pts.u[order[k]]; pv[k] = pts.v[order[k]]; prange[k] = pts.range[order[k]]; }
  std::vector<uint8_t> keep(n, 1);
  // One grid for all passes: removed points are skipped by the queries.
  const ImageKnn knn(pu, pv, {});
  std::vector<uint8_t> gone(n, 0);
  std::vector<uint32_t> todo = knn.CellOrder();  // first pass: every point, in grid order
  std::vector<float> kth(n, 0);  // squared distance to the k-th neighbour when last evaluated
  std::vector<uint8_t> removed_now(n, 0), dirty(n, 0);
  // Exact pre-test for the first pass. If a point's cell and its 8 neighbours hold >= k + 1
  // points, its k nearest neighbours lie within 3 cells of its cell (2 sqrt(2) < 3 cells away);
  // if no point there is nearer than d - gap_m, guard (a) cannot pass and the point is visible
  // without a query. Most points of open surfaces end here.
  const int nx = knn.Nx(), ny = knn.Ny();
  std::vector<float> near3;   // min range over the 7x7 cells around each cell
  std::vector<uint32_t> count3;  // points in the 3x3 cells around each cell
  if (o.guards) {
    std::vector<float> cmin(static_cast<size_t>(nx) * ny, std::numeric_limits<float>::infinity());
    for (size_t k = 0; k < n; ++k) {
      int cx, cy;
      knn.CellOf(pu[k], pv[k], &cx, &cy);
      float& m = cmin[static_cast<size_t>(cy) * nx + cx];
      m = std::min(m, prange[k]);
    }
    auto min_filter = [&](const std::vector<float>& in, int r) {
      std::vector<float> tmp(in.size()), out(in.size());
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          float m = std::numeric_limits<float>::infinity();
          for (int d = std::max(0, x - r); d <= std::min(nx - 1, x + r); ++d) m = std::min(m, in[static_cast<size_t>(y) * nx + d]);
          tmp[static_cast<size_t>(y) * nx + x] = m;
        }
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          float m = std::numeric_limits<float>::infinity();
          for (int d = std::max(0, y - r); d <= std::min(ny - 1, y + r); ++d) m = std::min(m, tmp[static_cast<size_t>(d) * nx + x]);
          out[static_cast<size_t>(y) * nx + x] = m;
        }
      return out;
    };
    near3 = min_filter(cmin, 3);
    count3.assign(cmin.size(), 0);
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        uint32_t c = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (x + dx >= 0 && x + dx < nx && y + dy >= 0 && y + dy < ny) c += knn.Count(x + dx, y + dy);
        count3[static_cast<size_t>(y) * nx + x] = c;
      }
  }
  for (int pass = 0; pass < std::max(1, o.max_iterations) && !todo.empty(); ++pass) {
    const auto t0 = std::chrono::steady_clock::now();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, todo.size(), 2048), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<uint32_t> nb;
      std::vector<float> d2, nr, du, dv;
      for (size_t t = r.begin(); t < r.end(); ++t) {
        const uint32_t i = todo[t];
        if (pass == 0 && o.guards) {
          int cx, cy;
          knn.CellOf(pu[i], pv[i], &cx, &cy);
          const size_t c = static_cast<size_t>(cy) * nx + cx;
          if (count3[c] >= static_cast<uint32_t>(o.k) + 1 && near3[c] >= prange[i] - static_cast<float>(o.gap_m)) {
            removed_now[i] = 0;
            continue;
          }
        }
        knn.Query(i, o.k, &nb, &d2, &gone);
        kth[i] = d2.empty() ? 0 : d2.back();
        nr.resize(nb.size()); du.resize(nb.size()); dv.resize(nb.size());
        for (size_t j = 0; j < nb.size(); ++j) {
          nr[j] = prange[nb[j]];
          du[j] = pu[nb[j]] - pu[i];
          dv[j] = pv[nb[j]] - pv[i];
        }
        removed_now[i] = IsHidden(prange[i], nr, du, dv, o);
      }
    });
    VisibilityPass p;
    p.evaluated = todo.size();
    std::vector<uint32_t> newly;
    for (uint32_t i : todo)
      if (removed_now[i]) newly.push_back(i);
    p.removed = newly.size();
    // Removals take effect together, after the pass (every point of a pass saw the same set).
    for (uint32_t i : newly) { gone[i] = 1; keep[i] = 0; removed_now[i] = 0; }
    todo.clear();
    if (!newly.empty() && o.max_iterations > 0) {
      // Points whose neighbourhood lost a member are evaluated again: the survivors within the
      // removed point's k-th distance (neighbouring points see similar densities, so this is
      // the set whose K-NN held it, up to density changes). It only chooses what to re-evaluate;
      // every evaluation uses exact K-NN.
      tbb::parallel_for(tbb::blocked_range<size_t>(0, newly.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<uint32_t> hits;
        for (size_t t = r.begin(); t < r.end(); ++t) {
          const uint32_t q = newly[t];
          knn.Radius(pu[q], pv[q], std::sqrt(kth[q]) * 1.0001f + 1e-6f, &hits);
          for (uint32_t j : hits)
            if (!gone[j]) dirty[j] = 1;  // benign race: every writer stores 1
        }
      });
      for (uint32_t i : knn.CellOrder())
        if (dirty[i]) { todo.push_back(i); dirty[i] = 0; }
    }
    p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.passes.push_back(p);
    if (newly.empty()) break;
  }
  for (size_t k = 0; k < n; ++k) res.keep[order[k]] = keep[k];
  for (uint8_t k : res.keep) (k ? res.kept : res.removed)++;
  return res;
}

}  // namespace dimkit::gt
