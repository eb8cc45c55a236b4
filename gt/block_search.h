// The batched K-NN of the visibility passes (internal to gt/; a header so that tests can hold
// it to brute force): one candidate gather per grid cell, then per query point a counting test
// for guard (a) or an exact selection of the k nearest.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "gt/knn_grid.h"

namespace dimkit::gt {

// Batched exact K-NN for the points of one cell: the surviving points of the cells within
// kBlock of it are gathered once; each query then scans that short contiguous list and selects
// its k nearest. The answer is exact when the k-th distance is shorter than the distance from
// the query to the outside of the block; otherwise (sparse places) the caller falls back to the
// grid's ring search. Ties are broken by index, as ImageKnn does, so both give the same set.
// The grid is one over points in cell order (ImageKnn::Permuted): cell c holds the points
// Start(c) .. Start(c + 1) - 1 of the arrays passed in.
class BlockSearch {
 public:
  static constexpr int kBlock = 2;

  void Gather(const ImageKnn& g, const std::vector<float>& pu, const std::vector<float>& pv,
              const std::vector<float>& pr, const std::vector<uint8_t>& gone, int cx, int cy) {
    const int x0 = std::max(0, cx - kBlock), x1 = std::min(g.Nx() - 1, cx + kBlock);
    const int y0 = std::max(0, cy - kBlock), y1 = std::min(g.Ny() - 1, cy + kBlock);
    cells_ = (x1 - x0 + 1) * (y1 - y0 + 1);
    size_t m = 0;
    for (int y = y0; y <= y1; ++y) {
      const size_t row = static_cast<size_t>(y) * g.Nx();
      m += g.Start(row + x1 + 1) - g.Start(row + x0);
    }
    u_.resize(m); v_.resize(m); r_.resize(m); id_.resize(m);
    m = 0;
    for (int y = y0; y <= y1; ++y) {
      const size_t row = static_cast<size_t>(y) * g.Nx();
      for (uint32_t s = g.Start(row + x0); s < g.Start(row + x1 + 1); ++s) {
        u_[m] = pu[s]; v_[m] = pv[s]; r_[m] = pr[s]; id_[m] = s;
        m += !gone[s];
      }
    }
    u_.resize(m); v_.resize(m); r_.resize(m); id_.resize(m);  // ids increase: rows in order, runs contiguous
  }

  // Squared distance from (qu, qv), in cell (cx, cy), to the outside of the gathered block: no
  // point left out is nearer.
  static float Reach2(const ImageKnn& g, float qu, float qv, int cx, int cy) {
    const double fx = (qu - g.CellU0(cx)) / g.Cell(), fy = (qv - g.CellV0(cy)) / g.Cell();
    const double margin = std::max(0.0, std::min({fx, 1 - fx, fy, 1 - fy}) - 1e-6);
    const double reach = (kBlock + margin) * g.Cell();
    return static_cast<float>(reach * reach);
  }

  // The squared radius NoFrontWithin tries: at the block's mean density it holds 1.2 k points.
  // Measured on the 10 M benchmark: 1.2 decides the most points; at 1.0 the count falls short
  // half of the time, above 1.5 a front point within the radius (but not among the k) is often
  // enough to fail the test.
  float Guess(const ImageKnn& g, int k) const {
    const double area = static_cast<double>(cells_) * g.Cell() * g.Cell();
    return u_.empty() ? 0.0f : static_cast<float>(1.2 * k * area / (M_PI * u_.size()));
  }

  // Guard (a) by counting, without selecting the k-th: when at least k gathered points besides
  // the query lie nearer than sqrt(t) and none of them has a range below `limit`, the k-th
  // nearest is nearer than sqrt(t), so no point in front is among the k nearest, and t bounds
  // the k-th squared distance from above. t <= Reach2 (so that no point left out could be
  // nearer). False when that does not hold; Select then decides. One vectorised pass with no
  // store: two in three searched points of a first pass end here. (Testing against the nearest
  // front point instead decides 10 % more of them, but its second pass made the whole slower.)
  bool NoFrontWithin(float qu, float qv, float limit, float t, int k) const {
    const size_t m = u_.size();
    const float* cu = u_.data();
    const float* cv = v_.data();
    const float* r = r_.data();
    int count = 0, front = 0;
    for (size_t s = 0; s < m; ++s) {
      const float du = cu[s] - qu, dv = cv[s] - qv;
      const int in = du * du + dv * dv < t;
      count += in;
      front |= in & (r[s] < limit);
    }
    // The query itself was counted (at distance 0; its range is not below its own limit).
    return t > 0 && !front && count - 1 >= k;
  }

  // Selects the k nearest gathered points to point i, given Reach2 of it: their squared
  // distances and the k-th, Kth(); false when the block cannot prove the answer exact.
  bool Select(const std::vector<float>& pu, const std::vector<float>& pv, uint32_t i, float reach2, int k) {
    const size_t m = u_.size();
    if (m < static_cast<size_t>(k) + 1) return false;
    const float qu = pu[i], qv = pv[i];
    // Selection of the k-th distance by a histogram over [0, reach^2) (bins of equal area, so
    // of similar counts): branch-free counting, then only the bin holding the k-th is sorted.
    // Distances >= reach^2 go to the last bin: if the k-th falls there, the block cannot prove
    // the answer and the caller searches the grid.
    constexpr int kBins = 32;
    // Slightly over kBins / reach^2, so that every distance >= reach^2 maps to >= kBins (float
    // rounding is 1e-7 relative); distances just under reach^2 may land there too, which merely
    // costs a grid search.
    const float scale = kBins / reach2 * (1 + 1e-5f);
    d2_.resize(m);
    bin_.resize(m);
    float* d2 = d2_.data();
    uint8_t* bin = bin_.data();
    const float* cu = u_.data();
    const float* cv = v_.data();
    for (size_t s = 0; s < m; ++s) {  // vectorised
      const float du = cu[s] - qu, dv = cv[s] - qv;
      d2[s] = du * du + dv * dv;
    }
    // The query itself is in the list (ids increase): out of reach.
    d2[std::lower_bound(id_.begin(), id_.end(), i) - id_.begin()] = std::numeric_limits<float>::infinity();
    for (size_t s = 0; s < m; ++s)  // vectorised: min and truncation, no branch
      bin[s] = static_cast<uint8_t>(static_cast<int>(std::min(d2[s] * scale, float{kBins})));
    // Four interleaved histograms: consecutive equal bins do not wait on each other's stores.
    int count[4][kBins + 1] = {};
    size_t s = 0;
    for (; s + 4 <= m; s += 4) {
      ++count[0][bin[s]]; ++count[1][bin[s + 1]]; ++count[2][bin[s + 2]]; ++count[3][bin[s + 3]];
    }
    for (; s < m; ++s) ++count[0][bin[s]];
    int b = 0, before = 0;
    auto in_bin = [&](int x) { return count[0][x] + count[1][x] + count[2][x] + count[3][x]; };
    while (b < kBins && before + in_bin(b) < k) before += in_bin(b++);
    if (b == kBins) return false;
    sel_.resize(m);
    size_t ns = 0;
    for (size_t t = 0; t < m; ++t) {  // no branch: one in ten or so is in the bin, at random
      sel_[ns] = d2[t];
      ns += bin[t] == b;
    }
    std::nth_element(sel_.begin(), sel_.begin() + (k - 1 - before), sel_.begin() + ns);
    kth_ = sel_[k - 1 - before];
    k_ = k;
    return true;
  }

  float Kth() const { return kth_; }

  // Whether a selected point may have a range below `limit`: 0 = none of the k nearest does,
  // 1 = one does, 2 = undecided (a point tied at the k-th distance does; the index order decides
  // whether it is among the k). Guard (a) of IsHidden in one vectorised pass, for most points the
  // whole decision.
  int AnyFront(float limit) const {
    const size_t m = d2_.size();
    const float* d2 = d2_.data();
    const float* r = r_.data();
    const float kth = kth_;  // a local: the loop then vectorises (no aliasing with the arrays)
    int in = 0, tie = 0;
    for (size_t t = 0; t < m; ++t) {
      const int front = r[t] < limit;
      in |= front & (d2[t] < kth);
      tie |= front & (d2[t] == kth);
    }
    return in ? 1 : tie ? 2 : 0;
  }

  // The selected points: indices and squared distances (ties at the k-th broken by index).
  void Output(std::vector<uint32_t>* out, std::vector<float>* dist2) const {
    const size_t m = d2_.size();
    const float* d2 = d2_.data();
    const float kth = kth_;
    out->resize(m);
    dist2->resize(m);
    uint32_t* o = out->data();
    float* od = dist2->data();
    size_t no = 0;
    for (size_t t = 0; t < m; ++t) { o[no] = id_[t]; od[no] = d2[t]; no += d2[t] < kth; }
    for (size_t t = 0; t < m && no < static_cast<size_t>(k_); ++t)
      if (d2[t] == kth) { o[no] = id_[t]; od[no] = d2[t]; ++no; }
    out->resize(no);
    dist2->resize(no);
  }

 private:
  std::vector<float> u_, v_, r_, d2_, sel_;
  float kth_ = 0;
  int k_ = 0, cells_ = 0;
  std::vector<uint32_t> id_;
  std::vector<uint8_t> bin_;
};

}  // namespace dimkit::gt
