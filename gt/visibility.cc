#include "gt/visibility.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

#include <tbb/parallel_for.h>

#include "core/counting_sort.h"
#include "core/error.h"
#include "core/memory.h"
#include "core/raster.h"
#include "gt/block_search.h"
#include "gt/knn_grid.h"

namespace dimkit::gt {

namespace {

// Order-preserving integer image of a float (any value but NaN), and back: integer min / max
// reductions vectorise, float ones do not without -ffast-math. Neighbourhoods are scanned
// several times per candidate point, so these scans are what IsHidden spends its time on.
int32_t Ordered(float x) {
  const int32_t b = std::bit_cast<int32_t>(x);
  return b ^ ((b >> 31) & 0x7fffffff);
}
float FromOrdered(int32_t k) { return std::bit_cast<float>(k ^ ((k >> 31) & 0x7fffffff)); }

}  // namespace

bool IsHidden(float d, const std::vector<float>& nr, const std::vector<float>& du,
              const std::vector<float>& dv, const VisibilityOptions& o) {
  // Nothing nearer than d - gap_m: nothing can hide p. Most points of any surface end here, so
  // this test comes first (it changes no decision: guard (a) below would fail too).
  if (o.guards) {
    const float limit = d - static_cast<float>(o.gap_m);
    int front = 0;
    for (float r : nr) front |= r < limit;
    if (!front) return false;
  }
  // Biasutti's range interval over N_p and p. With the guards on, neighbours behind p by more
  // than gap_m are left out: they cannot hide p, and a third, farther layer (ground beyond a
  // building) stretches dmax - dmin until a hidden facade point scores as visible.
  const float behind_limit = o.guards ? d + static_cast<float>(o.gap_m) : std::numeric_limits<float>::infinity();
  const int32_t own = Ordered(d);
  int32_t kmin = own, kmax = own;
  for (float r : nr) {
    const bool in = r <= behind_limit;
    kmin = std::min(kmin, in ? Ordered(r) : own);
    kmax = std::max(kmax, in ? Ordered(r) : own);
  }
  const float dmin = FromOrdered(kmin), dmax = FromOrdered(kmax);
  if (dmax - dmin <= 0) return false;
  // V = exp(-x^2) < V_th  <=>  x^2 > -ln V_th (no exp per point).
  const double x = (d - dmin) / double(dmax - dmin);
  if (x * x <= -std::log(o.v_threshold)) return false;
  if (!o.guards) return true;
  // (a) Walking down the sorted ranges from d, the first step larger than gap_m ends p's own
  // surface: everything nearer than that step is "in front" of p. (The largest gap would often
  // fall between two front surfaces, roof and facade, and leave a one-sided front group.)
  // Without sorting: every range in [floor - gap_m, floor) is reached by steps of at most gap_m
  // (taken in descending order), so the walk's floor jumps to the lowest of them until none is
  // left; the split is then the highest range below the floor. One to three scans of N_p.
  // The last scan (no step left) also gives the split.
  const float gap = static_cast<float>(o.gap_m);
  constexpr int32_t kNone = std::numeric_limits<int32_t>::min();  // below Ordered(-inf)
  float floor = d;
  int32_t split_key = kNone;
  for (;;) {
    const int32_t at = Ordered(floor);
    int32_t lowest = at, highest = kNone;
    for (float r : nr) {
      const int32_t k = Ordered(r);
      // Selections as masks: GCC vectorises these reductions, not their ?: forms.
      const int32_t below = -static_cast<int32_t>(r < floor);
      const int32_t step = below & -static_cast<int32_t>(floor - r <= gap);
      lowest = std::min(lowest, (k & step) | (at & ~step));
      highest = std::max(highest, (k & below) | (kNone & ~below));
    }
    if (lowest == at) {
      split_key = highest;
      break;
    }
    floor = FromOrdered(lowest);
  }
  if (split_key == kNone) return false;
  const float split = FromOrdered(split_key);
  // (b) The front group (ranges <= split) must surround p: no angular gap of surround_deg or
  // more between consecutive directions (Surrounds: no atan2, and no sort for the default).
  // (c) A point of the front group within near_front_px of p shares p's pixel neighbourhood:
  // its nearer surface covers p whether or not the group surrounds p. At a roof's border the
  // front group is one-sided, and hidden ground just inside the border would otherwise stay;
  // the selection would drop such a point from the GT anyway (its 3 x 3 front test), this
  // decides it where the passes and the wall test can use it.
  if (o.near_front_px > 0) {
    const float near2 = static_cast<float>(o.near_front_px * o.near_front_px);
    for (size_t i = 0; i < nr.size(); ++i)
      if (nr[i] <= split && du[i] * du[i] + dv[i] * dv[i] <= near2) return true;
  }
  thread_local std::vector<float> fx, fy;
  fx.clear();
  fy.clear();
  for (size_t i = 0; i < nr.size(); ++i) {
    if (nr[i] > split || (du[i] == 0 && dv[i] == 0)) continue;
    fx.push_back(du[i]);
    fy.push_back(dv[i]);
  }
  return Surrounds(fx, fy, o.surround_deg);
}

namespace {

// Diamond angle in [0, 4): 0 along +x, increasing counter-clockwise as atan2(y, x) does, one
// division.
float PseudoAngle(float x, float y) {
  const float t = y / (std::abs(x) + std::abs(y));
  return x >= 0 ? (y >= 0 ? t : 4 + t) : 2 - t;
}

// Whether the counter-clockwise angle from a to b is below `limit` (radians, cos_limit its
// cosine), given whether that angle is at most 180 degrees: then by the dot product alone. The
// half comes from the pseudo-angles (antipodes differ by exactly 2 there), not from the sign of
// the cross product, which rounding flips for two points in the same direction: a zero angle
// then read as a full turn and denied the surround.
bool BelowLimit(float ax, float ay, float bx, float by, bool upper_half, double limit, double cos_limit) {
  const double dot = double(ax) * bx + double(ay) * by;
  const double c = cos_limit * std::sqrt((double(ax) * ax + double(ay) * ay) * (double(bx) * bx + double(by) * by));
  if (limit <= M_PI) return upper_half && dot > c;
  return upper_half || dot < c;
}

}  // namespace

bool SurroundsReference(const std::vector<float>& x, const std::vector<float>& y, double limit_deg) {
  struct Dir { float key, x, y; };
  std::vector<Dir> dirs;
  for (size_t i = 0; i < x.size(); ++i) dirs.push_back({PseudoAngle(x[i], y[i]), x[i], y[i]});
  if (dirs.size() < 3) return false;
  std::sort(dirs.begin(), dirs.end(), [](const Dir& a, const Dir& b) { return a.key < b.key; });
  if (dirs.front().key == dirs.back().key) return false;  // one direction: a 360 degree gap
  const double limit = limit_deg * M_PI / 180.0, cos_limit = std::cos(limit);
  for (size_t i = 0; i + 1 < dirs.size(); ++i) {
    const Dir &a = dirs[i], &b = dirs[i + 1];
    if (!BelowLimit(a.x, a.y, b.x, b.y, b.key - a.key < 2, limit, cos_limit)) return false;
  }
  const Dir &a = dirs.back(), &b = dirs.front();
  return BelowLimit(a.x, a.y, b.x, b.y, b.key + 4 - a.key < 2, limit, cos_limit);
}

bool Surrounds(const std::vector<float>& x, const std::vector<float>& y, double limit_deg) {
  const size_t n = x.size();
  if (n < 3) return false;
  if (limit_deg <= 180) return SurroundsReference(x, y, limit_deg);
  // A gap >= limit leaves the directions in an arc of at most 360 - limit < 180 degrees, which
  // holds the first direction: relative to it they then span less than 180 degrees, and the gap
  // is the one from the last (counter-clockwise) to the first of them. Their order relative to
  // direction 0 is that of the pseudo-angle of (dot, cross) with it, shifted to (-2, 2].
  const float x0 = x[0], y0 = y[0];
  size_t lo = 0, hi = 0;
  float key_lo = 0, key_hi = 0;
  for (size_t i = 1; i < n; ++i) {
    const float dot = x0 * x[i] + y0 * y[i], cross = x0 * y[i] - y0 * x[i];
    float key = PseudoAngle(dot, cross);
    if (key > 2) key -= 4;
    if (key < key_lo) { key_lo = key; lo = i; }
    if (key > key_hi) { key_hi = key; hi = i; }
  }
  if (key_lo == key_hi) return false;  // one direction: a 360 degree gap
  // The gap from hi round to lo is 360 degrees minus their span, so at most 180 when the span
  // is 180 or more.
  const double limit = limit_deg * M_PI / 180.0;
  return BelowLimit(x[hi], y[hi], x[lo], y[lo], key_hi - key_lo >= 2, limit, std::cos(limit));
}

namespace {

// Per-cell tables of MarkChanged, kept from pass to pass (fresh pages are what new ones cost).
struct MarkScratch {
  std::vector<uint32_t> first, sat;
};

// After a pass: marks the survivors whose K-NN held a point just removed, i.e. survivors p with
// d(p, q) <= reach(p) for a removed q (reach = sqrt(kth[p])). Only they can change their
// decision, so evaluating them alone gives what evaluating every survivor would. Checked from
// the survivors' side: a summed-area table of the removed points per cell says in O(1) whether
// any lies in the cell box a reach spans, so whole cells (with their largest reach,
// cell_reach2) and then single points far from every removal are passed over; the others test
// the removed points of their box. (From the removed points' side, each survivor near a cluster
// of removals was tested once per removal around it: twice the time of the first pass.) Points
// passed by the pre-test have kth < 0: they are never marked here (FilterVisibility handles
// them). `removed` is in index order, which is cell order.
void MarkChanged(const ImageKnn& g, const std::vector<float>& pu, const std::vector<float>& pv,
                 const std::vector<uint8_t>& gone, const std::vector<float>& kth,
                 const std::vector<float>& cell_reach2, const std::vector<uint32_t>& removed,
                 MarkScratch* scratch, std::vector<uint8_t>* dirty) {
  const int nx = g.Nx(), ny = g.Ny();
  const size_t cells = static_cast<size_t>(nx) * ny;
  // The removed points of cell c: removed[first[c]] .. removed[first[c + 1] - 1].
  std::vector<uint32_t>& first = scratch->first;
  ResizeHuge(&first, cells + 1);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cells + 1, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    size_t k = std::lower_bound(removed.begin(), removed.end(), g.Start(r.begin())) - removed.begin();
    for (size_t c = r.begin(); c < r.end(); ++c) {
      const uint32_t begin = c < cells ? g.Start(c) : std::numeric_limits<uint32_t>::max();
      while (k < removed.size() && removed[k] < begin) ++k;
      first[c] = static_cast<uint32_t>(k);
    }
  });
  // sat[(y + 1) * (nx + 1) + x + 1] = removed points in cells [0, x] x [0, y].
  // Row 0 and column 0 stay zero; the rest is rewritten every time.
  const size_t sw = static_cast<size_t>(nx) + 1;
  std::vector<uint32_t>& sat = scratch->sat;
  ResizeHuge(&sat, sw * (ny + 1), 0u);
  tbb::parallel_for(0, ny, [&](int y) {
    uint32_t run = 0;
    for (int x = 0; x < nx; ++x) {
      const size_t c = static_cast<size_t>(y) * nx + x;
      run += first[c + 1] - first[c];
      sat[(y + 1) * sw + x + 1] = run;
    }
  });
  tbb::parallel_for(tbb::blocked_range<size_t>(1, sw, 512), [&](const tbb::blocked_range<size_t>& r) {
    for (int y = 1; y < ny; ++y)
      for (size_t x = r.begin(); x < r.end(); ++x) sat[(y + 1) * sw + x] += sat[y * sw + x];
  });
  // Cells [x0, x1] x [y0, y1] of the box of radius `reach` around a position (the slack covers
  // points sitting up to 1e-4 px outside their cell), and whether it holds a removed point.
  struct Box { int x0, y0, x1, y1; };
  auto box_of = [&](double u0, double v0, double u1, double v1, double reach) {
    Box b;
    const double pad = reach + 1e-3;
    g.CellOf(static_cast<float>(u0 - pad), static_cast<float>(v0 - pad), &b.x0, &b.y0);
    g.CellOf(static_cast<float>(u1 + pad), static_cast<float>(v1 + pad), &b.x1, &b.y1);
    return b;
  };
  auto any_in = [&](const Box& b) {
    return sat[(b.y1 + 1) * sw + b.x1 + 1] - sat[b.y0 * sw + b.x1 + 1] - sat[(b.y1 + 1) * sw + b.x0] +
               sat[b.y0 * sw + b.x0] != 0;
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cells, 1 << 12), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t c = r.begin(); c < r.end(); ++c) {
      // (A reach of 0 is real: K points at the query's own position. It still needs the test.)
      if (g.Start(c) == g.Start(c + 1)) continue;
      const int cx = static_cast<int>(c % nx), cy = static_cast<int>(c / nx);
      const double cell_reach = std::sqrt(double(cell_reach2[c])) * (1 + 1e-6);
      if (!any_in(box_of(g.CellU0(cx), g.CellV0(cy), g.CellU0(cx + 1), g.CellV0(cy + 1), cell_reach))) continue;
      for (uint32_t s = g.Start(c); s < g.Start(c + 1); ++s) {
        if (gone[s] || kth[s] < 0) continue;
        const Box b = box_of(pu[s], pv[s], pu[s], pv[s], std::sqrt(double(kth[s])) * (1 + 1e-6));
        if (!any_in(b)) continue;
        bool hit = false;
        for (int y = b.y0; y <= b.y1 && !hit; ++y) {
          const size_t row = static_cast<size_t>(y) * nx;
          for (uint32_t t = first[row + b.x0]; t < first[row + b.x1 + 1]; ++t) {
            const float du = pu[s] - pu[removed[t]], dv = pv[s] - pv[removed[t]];
            if (du * du + dv * dv <= kth[s]) { hit = true; break; }
          }
        }
        if (hit) (*dirty)[s] = 1;
      }
    }
  });
}

// The positions t in [0, n) with take(t), in increasing order: the parallel stable counting
// sort with a single key, positions without it left out. take is called twice per position.
template <class Take>
std::vector<uint32_t> CollectInOrder(size_t n, Take take) {
  std::vector<uint32_t> out;
  std::vector<size_t> start;
  StableCountingSort(n, 1, [&](size_t t) { return take(t) ? 0u : 1u; }, &out, &start);
  return out;
}

}  // namespace

VisibilityResult FilterVisibility(const ProjectedPoints& pts, const VisibilityOptions& o) {
  o.Check();
  const size_t n = pts.Size();
  VisibilityResult res;
  ResizeHuge(&res.keep, n, uint8_t{1});
  if (n == 0) return res;
  // Work on the points permuted into grid-cell order: image-plane neighbours are then also
  // neighbours in memory, and the points of one grid row of cells are one contiguous range.
  const ImageKnn sorter(pts.u, pts.v, {}, 0, /*coordinates=*/false);
  const std::vector<uint32_t>& order = sorter.CellOrder();
  std::vector<float> pu, pv, prange;
  ResizeHuge(&pu, n); ResizeHuge(&pv, n); ResizeHuge(&prange, n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin(); k < r.end(); ++k) {
      pu[k] = pts.u[order[k]]; pv[k] = pts.v[order[k]]; prange[k] = pts.range[order[k]];
    }
  });
  // One grid for all passes: removed points are skipped by the queries. Over the permuted points
  // its cell order is the identity (cell c holds indices [Start(c), Start(c + 1))).
  const ImageKnn knn = sorter.Permuted(pu, pv);
  const int nx = knn.Nx(), ny = knn.Ny();
  const float gap = static_cast<float>(o.gap_m);

  std::vector<uint8_t> gone, removed_now, dirty;
  ResizeHuge(&gone, n, uint8_t{0}); ResizeHuge(&removed_now, n, uint8_t{0});
  ResizeHuge(&dirty, n, uint8_t{0});
  // Squared reach of each point's K-NN when last searched (the k-th distance, or the upper bound
  // of it that NoFrontWithin proved); -1 for a point last passed by the pre-test. A later removal
  // can change a searched point's decision only if the removed point lay within that reach (a
  // bound marks a few more points for evaluation: 2.14 M instead of 2.13 M in the second pass).
  // Per cell, the largest reach seen so far (an upper bound, which is all MarkChanged needs).
  std::vector<float> kth, cell_reach2;
  ResizeHuge(&kth, n, 0.0f);
  ResizeHuge(&cell_reach2, static_cast<size_t>(nx) * ny, 0.0f);
  MarkScratch mark_scratch;

  // Exact pre-test: if a point's cell and its 8 neighbours hold >= k + 1 surviving points, its k
  // nearest neighbours lie within that 3 x 3 block, hence within 3 cells of its cell; if no point
  // there is nearer than d - gap_m, guard (a) fails and the point is visible without a search.
  // The 7 x 7 minimum is computed once: removals only raise the true minimum, so the first one
  // stays a valid lower bound. A point passed so stays visible as long as its 3 x 3 block keeps
  // k + 1 points, whatever is removed around it; it is evaluated again only when the block
  // falls below that.
  Raster<float> near3;          // min range over the 7 x 7 cells around each cell
  std::vector<uint32_t> alive;  // surviving points per cell
  if (o.guards) {
    Raster<float> cmin(nx, ny, std::numeric_limits<float>::infinity());
    ResizeHuge(&alive, cmin.Size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, cmin.Size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t c = r.begin(); c < r.end(); ++c) {
        alive[c] = knn.Start(c + 1) - knn.Start(c);
        for (uint32_t s = knn.Start(c); s < knn.Start(c + 1); ++s) cmin.Data()[c] = std::min(cmin.Data()[c], prange[s]);
      }
    });
    near3 = MinFilter(cmin, 3);
  }
  const uint32_t enough = static_cast<uint32_t>(o.k) + 1;
  auto alive3 = [&](int cx, int cy) {
    uint32_t a = 0;
    for (int y = std::max(0, cy - 1); y <= std::min(ny - 1, cy + 1); ++y)
      for (int x = std::max(0, cx - 1); x <= std::min(nx - 1, cx + 1); ++x) a += alive[static_cast<size_t>(y) * nx + x];
    return a;
  };

  // The points to evaluate, in cell order, and where each cell's run of them starts.
  std::vector<uint32_t> todo, todo_cell;
  std::vector<size_t> groups;
  // The first pass evaluates every point, in cell order: todo is then implicit (0 .. n-1).
  bool every = true;
  size_t todo_n = n;
  auto todo_at = [&](size_t t) { return every ? static_cast<uint32_t>(t) : todo[t]; };
  // Groups: in the first pass the cells themselves (group c = todo positions Start(c) ..
  // Start(c + 1), empty for empty cells); later, the runs of todo points sharing a cell.
  const size_t cells = static_cast<size_t>(nx) * ny;
  auto group_count = [&] { return every ? cells : groups.size() - 1; };
  auto group_begin = [&](size_t g) { return every ? size_t{knn.Start(g)} : groups[g]; };
  auto group_end = [&](size_t g) { return every ? size_t{knn.Start(g + 1)} : groups[g + 1]; };
  for (int pass = 0; pass < std::max(1, o.max_iterations) && todo_n > 0; ++pass) {
    const auto t0 = std::chrono::steady_clock::now();
    std::atomic<uint64_t> searched{0};
    // One group = the todo points of one cell: one candidate gather serves them all, and one
    // task owns the cell's reach bound.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, group_count(), 16), [&](const tbb::blocked_range<size_t>& r) {
      BlockSearch block;
      std::vector<uint32_t> nb;
      std::vector<float> d2, nr, du, dv;
      uint64_t my_searched = 0;
      for (size_t g = r.begin(); g < r.end(); ++g) {
        bool gathered = false;
        float guess = 0;
        for (size_t t = group_begin(g), end = group_end(g); t < end; ++t) {
          const uint32_t i = todo_at(t);
          int cx, cy;
          knn.CellOf(pu[i], pv[i], &cx, &cy);
          if (o.guards && near3.At(cx, cy) >= prange[i] - gap && alive3(cx, cy) >= enough) {
            kth[i] = -1;
            removed_now[i] = 0;
            continue;
          }
          ++my_searched;
          if (!gathered) {
            block.Gather(knn, pu, pv, prange, gone, cx, cy);
            guess = block.Guess(knn, o.k);
            gathered = true;
          }
          float reach2 = 0;
          int front = 2;
          const float block_reach2 = BlockSearch::Reach2(knn, pu[i], pv[i], cx, cy);
          if (o.guards && block.NoFrontWithin(pu[i], pv[i], prange[i] - gap, std::min(guess, block_reach2), o.k)) {
            reach2 = std::min(guess, block_reach2);  // a bound, not the k-th: enough for MarkChanged
            front = 0;
          } else if (block.Select(pu, pv, i, block_reach2, o.k)) {
            reach2 = block.Kth();
            // Most searched points have no neighbour in front by gap_m: visible (IsHidden's
            // first test), without building the neighbour list.
            if (o.guards) front = block.AnyFront(prange[i] - gap);
            if (front != 0) block.Output(&nb, &d2);
          } else {
            knn.Query(i, o.k, &nb, &d2, &gone);
            for (float x : d2) reach2 = std::max(reach2, x);
          }
          kth[i] = reach2;
          float& cr = cell_reach2[static_cast<size_t>(cy) * nx + cx];
          cr = std::max(cr, reach2);
          if (front == 0) {
            removed_now[i] = 0;
            continue;
          }
          nr.resize(nb.size()); du.resize(nb.size()); dv.resize(nb.size());
          for (size_t j = 0; j < nb.size(); ++j) {
            nr[j] = prange[nb[j]];
            du[j] = pu[nb[j]] - pu[i];
            dv[j] = pv[nb[j]] - pv[i];
          }
          removed_now[i] = IsHidden(prange[i], nr, du, dv, o);
        }
      }
      searched += my_searched;
    });
    VisibilityPass p;
    p.evaluated = todo_n;
    p.searched = searched;
    std::vector<uint32_t> newly = CollectInOrder(todo_n, [&](size_t t) { return removed_now[todo_at(t)] != 0; });
    if (!every)
      for (uint32_t& t : newly) t = todo[t];  // positions in todo to point indices
    p.removed = newly.size();
    // Removals take effect together, after the pass (every point of a pass saw the same set).
    tbb::parallel_for(tbb::blocked_range<size_t>(0, newly.size(), 1 << 12), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t t = r.begin(); t < r.end(); ++t) {
        const uint32_t i = newly[t];
        gone[i] = 1;
        removed_now[i] = 0;
        if (o.guards) std::atomic_ref<uint32_t>(alive[knn.CellIndex(pu[i], pv[i])]).fetch_sub(1, std::memory_order_relaxed);
      }
    });
    todo.clear();
    every = false;
    if (!newly.empty() && pass + 1 < std::max(1, o.max_iterations)) {
      MarkChanged(knn, pu, pv, gone, kth, cell_reach2, newly, &mark_scratch, &dirty);
      // Pre-tested points whose 3 x 3 block fell below k + 1 points: around the cells that
      // lost points (newly is in cell order, so each such cell comes as one run).
      if (o.guards) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, newly.size(), 1 << 12), [&](const tbb::blocked_range<size_t>& r) {
          for (size_t t = r.begin(); t < r.end(); ++t) {
            const size_t c = knn.CellIndex(pu[newly[t]], pv[newly[t]]);
            if (t > 0 && knn.CellIndex(pu[newly[t - 1]], pv[newly[t - 1]]) == c) continue;
            const int cx = static_cast<int>(c % nx), cy = static_cast<int>(c / nx);
            for (int y = std::max(0, cy - 1); y <= std::min(ny - 1, cy + 1); ++y)
              for (int x = std::max(0, cx - 1); x <= std::min(nx - 1, cx + 1); ++x) {
                if (alive3(x, y) >= enough) continue;
                const size_t cc = static_cast<size_t>(y) * nx + x;
                for (uint32_t s = knn.Start(cc); s < knn.Start(cc + 1); ++s)
                  if (!gone[s] && kth[s] < 0) std::atomic_ref<uint8_t>(dirty[s]).store(1, std::memory_order_relaxed);
              }
          }
        });
      }
      todo = CollectInOrder(n, [&](size_t i) { return dirty[i] != 0; });
      tbb::parallel_for(tbb::blocked_range<size_t>(0, todo.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t t = r.begin(); t < r.end(); ++t) dirty[todo[t]] = 0;
      });
      // Group the new todo points by cell (todo is in index order, hence cell order).
      ResizeHuge(&todo_cell, todo.size());
      tbb::parallel_for(tbb::blocked_range<size_t>(0, todo.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t t = r.begin(); t < r.end(); ++t) todo_cell[t] = static_cast<uint32_t>(knn.CellIndex(pu[todo[t]], pv[todo[t]]));
      });
      groups.clear();
      for (size_t t = 0; t < todo.size(); ++t)
        if (t == 0 || todo_cell[t] != todo_cell[t - 1]) groups.push_back(t);
      groups.push_back(todo.size());
    }
    todo_n = todo.size();
    p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.passes.push_back(p);
    if (newly.empty()) break;
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin(); k < r.end(); ++k) res.keep[order[k]] = !gone[k];
  });
  for (const VisibilityPass& p : res.passes) res.removed += p.removed;
  res.kept = n - res.removed;
  return res;
}

VisibilityResult FilterVisibilityReference(const ProjectedPoints& pts, const VisibilityOptions& o) {
  o.Check();
  const size_t n = pts.Size();
  VisibilityResult res;
  res.keep.assign(n, 1);
  std::vector<float> nr, du, dv;
  std::vector<std::pair<float, uint32_t>> cand;
  for (int pass = 0; pass < std::max(1, o.max_iterations); ++pass) {
    VisibilityPass p;
    std::vector<uint32_t> newly;
    for (uint32_t i = 0; i < n; ++i) {
      if (!res.keep[i]) continue;
      ++p.evaluated;
      ++p.searched;
      cand.clear();
      for (uint32_t j = 0; j < n; ++j) {
        if (j == i || !res.keep[j]) continue;
        const float a = pts.u[j] - pts.u[i], b = pts.v[j] - pts.v[i];
        cand.emplace_back(a * a + b * b, j);
      }
      const size_t k = std::min<size_t>(o.k, cand.size());
      std::partial_sort(cand.begin(), cand.begin() + k, cand.end());
      nr.clear(); du.clear(); dv.clear();
      for (size_t j = 0; j < k; ++j) {
        nr.push_back(pts.range[cand[j].second]);
        du.push_back(pts.u[cand[j].second] - pts.u[i]);
        dv.push_back(pts.v[cand[j].second] - pts.v[i]);
      }
      if (IsHidden(pts.range[i], nr, du, dv, o)) newly.push_back(i);
    }
    p.removed = newly.size();
    for (uint32_t i : newly) res.keep[i] = 0;
    res.passes.push_back(p);
    if (newly.empty()) break;
  }
  for (uint8_t k : res.keep) (k ? res.kept : res.removed)++;
  return res;
}

}  // namespace dimkit::gt
