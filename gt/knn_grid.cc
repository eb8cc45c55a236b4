#include "gt/knn_grid.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "core/error.h"
#include "core/counting_sort.h"
#include "core/memory.h"

namespace dimkit::gt {

ImageKnn::ImageKnn(const std::vector<float>& u, const std::vector<float>& v,
                   const std::vector<uint32_t>& active_in, double cell, bool coordinates)
    : u_(u), v_(v) {
  // No active list: every point, without materialising 0 .. n-1.
  const bool every = active_in.empty();
  const size_t n = every ? u.size() : active_in.size();
  auto id = [&](size_t k) { return every ? static_cast<uint32_t>(k) : active_in[k]; };
  struct Box { float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f; };
  const Box box = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 1 << 16), Box(),
      [&](const tbb::blocked_range<size_t>& r, Box b) {
        for (size_t k = r.begin(); k < r.end(); ++k) {
          const uint32_t i = id(k);
          b.umin = std::min(b.umin, u[i]); b.umax = std::max(b.umax, u[i]);
          b.vmin = std::min(b.vmin, v[i]); b.vmax = std::max(b.vmax, v[i]);
        }
        return b;
      },
      [](Box a, const Box& b) {
        a.umin = std::min(a.umin, b.umin); a.umax = std::max(a.umax, b.umax);
        a.vmin = std::min(a.vmin, b.vmin); a.vmax = std::max(a.vmax, b.vmax);
        return a;
      });
  float umin = box.umin, umax = box.umax, vmin = box.vmin, vmax = box.vmax;
  if (n == 0) { umin = umax = vmin = vmax = 0; }
  const double area = std::max(1.0, double(umax - umin) * double(vmax - vmin));
  cell_ = cell > 0 ? cell : std::max(0.25, std::sqrt(4.0 * area / std::max<size_t>(1, n)));
  u0_ = umin;
  v0_ = vmin;
  nx_ = std::max(1, static_cast<int>((umax - umin) / cell_) + 1);
  ny_ = std::max(1, static_cast<int>((vmax - vmin) / cell_) + 1);
  DIMKIT_CHECK_MSG(static_cast<double>(nx_) * ny_ < 4e9, "grid too large");
  // The cell of each point, computed once, in parallel.
  std::vector<uint32_t> cell_of;
  ResizeHuge(&cell_of, n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin(); k < r.end(); ++k) {
      const uint32_t i = id(k);
      const int cx = std::min(nx_ - 1, static_cast<int>((u[i] - u0_) / cell_));
      const int cy = std::min(ny_ - 1, static_cast<int>((v[i] - v0_) / cell_));
      cell_of[k] = static_cast<uint32_t>(cy) * nx_ + cx;
    }
  });
  // Stable counting sort by cell, in two stable passes so that both run in parallel: by row of
  // cells over the whole input, then by column within each row. The result is the serial
  // counting sort by row-major cell index.
  std::vector<uint32_t> by_row;
  std::vector<size_t> row_start;
  const uint32_t nx = static_cast<uint32_t>(nx_);
  StableCountingSort(n, static_cast<uint32_t>(ny_), [&](size_t k) { return cell_of[k] / nx; }, &by_row, &row_start);
  ResizeHuge(&start_, static_cast<size_t>(nx_) * ny_ + 1, 0u);
  ResizeHuge(&items_, n);
  tbb::parallel_for(tbb::blocked_range<int>(0, ny_, 8), [&](const tbb::blocked_range<int>& rows) {
    std::vector<uint32_t> fill(nx_ + 1);
    for (int y = rows.begin(); y < rows.end(); ++y) {
      std::fill(fill.begin(), fill.end(), 0u);
      const size_t a = row_start[y], b = row_start[y + 1];
      for (size_t t = a; t < b; ++t) ++fill[cell_of[by_row[t]] % nx + 1];
      uint32_t* st = &start_[static_cast<size_t>(y) * nx_];
      for (uint32_t x = 0; x < nx; ++x) {
        fill[x + 1] += fill[x];
        st[x] = static_cast<uint32_t>(a + fill[x]);
      }
      for (size_t t = a; t < b; ++t) {
        const uint32_t k = by_row[t];
        items_[a + fill[cell_of[k] % nx]++] = id(k);
      }
    }
  });
  start_.back() = static_cast<uint32_t>(n);
  if (!coordinates) return;
  ResizeHuge(&su_, n);
  ResizeHuge(&sv_, n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t s = r.begin(); s < r.end(); ++s) { su_[s] = u[items_[s]]; sv_[s] = v[items_[s]]; }
  });
}

ImageKnn ImageKnn::Permuted(const std::vector<float>& u, const std::vector<float>& v) const {
  DIMKIT_CHECK(u.size() == items_.size() && v.size() == items_.size());
  ImageKnn g(*this, u, v);
  g.permuted_ = true;
  return g;
}

void ImageKnn::QueryPoint(float qu, float qv, int k, uint32_t exclude, std::vector<uint32_t>* out,
                          std::vector<float>* dist2, const std::vector<uint8_t>* removed) const {
  // Candidates kept as a max-heap of the best k (distance, index).
  thread_local std::vector<std::pair<float, uint32_t>> heap;  // no allocation per query
  heap.clear();
  heap.reserve(k + 1);
  const float* su = SortedU();
  const float* sv = SortedV();
  const int cx = std::clamp(static_cast<int>(std::floor((qu - u0_) / cell_)), 0, nx_ - 1);
  const int cy = std::clamp(static_cast<int>(std::floor((qv - v0_) / cell_)), 0, ny_ - 1);
  // Distance from the query to the outside of the searched block of rings 0..r is at least
  // (r + margin) cells, margin = the query's distance to its own cell's nearest border.
  const double fx = (qu - u0_) / cell_ - cx, fy = (qv - v0_) / cell_ - cy;
  const double margin = std::max(0.0, std::min({fx, 1 - fx, fy, 1 - fy}));
  const int max_r = std::max(nx_, ny_);
  for (int r = 0; r <= max_r; ++r) {
    for (int y = cy - r; y <= cy + r; ++y) {
      if (y < 0 || y >= ny_) continue;
      const bool edge_row = (y == cy - r || y == cy + r);
      for (int x = cx - r; x <= cx + r; x += (edge_row || r == 0) ? 1 : 2 * r) {
        if (x < 0 || x >= nx_) continue;
        const size_t c = static_cast<size_t>(y) * nx_ + x;
        for (uint32_t s = start_[c]; s < start_[c + 1]; ++s) {
          const float du = su[s] - qu, dv = sv[s] - qv;
          const float d2 = du * du + dv * dv;
          const bool full = static_cast<int>(heap.size()) == k;
          if (full && d2 >= heap.front().first) continue;
          const uint32_t j = Item(s);
          if (j == exclude || (removed && (*removed)[j])) continue;
          if (!full) {
            heap.emplace_back(d2, j);
            std::push_heap(heap.begin(), heap.end());
          } else if (d2 < heap.front().first) {
            std::pop_heap(heap.begin(), heap.end());
            heap.back() = {d2, j};
            std::push_heap(heap.begin(), heap.end());
          }
        }
      }
    }
    if (static_cast<int>(heap.size()) == k) {
      const double reach = (r + margin) * cell_;
      if (heap.front().first <= reach * reach) break;
    }
  }
  std::sort_heap(heap.begin(), heap.end());
  out->clear();
  dist2->clear();
  for (const auto& [d2, j] : heap) {
    out->push_back(j);
    dist2->push_back(d2);
  }
}

void ImageKnn::Query(uint32_t i, int k, std::vector<uint32_t>* out, std::vector<float>* dist2,
                     const std::vector<uint8_t>* removed) const {
  QueryPoint(u_[i], v_[i], k, i, out, dist2, removed);
}

void ImageKnn::Radius(float qu, float qv, float radius, std::vector<uint32_t>* out) const {
  out->clear();
  const int x0 = std::max(0, static_cast<int>(std::floor((qu - radius - u0_) / cell_)));
  const int x1 = std::min(nx_ - 1, static_cast<int>(std::floor((qu + radius - u0_) / cell_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((qv - radius - v0_) / cell_)));
  const int y1 = std::min(ny_ - 1, static_cast<int>(std::floor((qv + radius - v0_) / cell_)));
  const float r2 = radius * radius;
  const float* su = SortedU();
  const float* sv = SortedV();
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const size_t c = static_cast<size_t>(y) * nx_ + x;
      for (uint32_t s = start_[c]; s < start_[c + 1]; ++s) {
        const float du = su[s] - qu, dv = sv[s] - qv;
        if (du * du + dv * dv <= r2) out->push_back(Item(s));
      }
    }
}

void BruteKnn(const std::vector<float>& u, const std::vector<float>& v,
              const std::vector<uint32_t>& active, uint32_t i, int k, std::vector<float>* dist2) {
  dist2->clear();
  for (uint32_t j : active) {
    if (j == i) continue;
    const float du = u[j] - u[i], dv = v[j] - v[i];
    dist2->push_back(du * du + dv * dv);
  }
  std::sort(dist2->begin(), dist2->end());
  if (static_cast<int>(dist2->size()) > k) dist2->resize(k);
}

}  // namespace dimkit::gt
