// Exact K nearest neighbours in the image plane, on a uniform grid of cells (counting sort,
// ring search). Equal to brute-force planar K-NN (tests check it); neighbours are returned by
// increasing distance, the query point itself excluded.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dimkit::gt {

class ImageKnn {
 public:
  // Points (u[i], v[i]) for the indices in `active` (all points when empty). `cell` in pixels;
  // 0 chooses it from the density (about 4 points per cell). coordinates = false builds only
  // the cell order (CellOrder, Start, Count): no query may be made.
  ImageKnn(const std::vector<float>& u, const std::vector<float>& v,
           const std::vector<uint32_t>& active, double cell = 0, bool coordinates = true);

  // The same grid over the points permuted into cell order: u[k], v[k] must be the position of
  // CellOrder()[k]. The result's cell order is the identity; no recount.
  ImageKnn Permuted(const std::vector<float>& u, const std::vector<float>& v) const;

  // The k nearest active points to active point `i` (an index into u/v), excluding i and, when
  // `removed` is given, every point j with removed[j] != 0 (points dropped since the grid was
  // built). `out` receives indices, `dist2` their squared distances. Thread-safe.
  void Query(uint32_t i, int k, std::vector<uint32_t>* out, std::vector<float>* dist2,
             const std::vector<uint8_t>* removed = nullptr) const;
  // The same for an arbitrary position.
  void QueryPoint(float qu, float qv, int k, uint32_t exclude, std::vector<uint32_t>* out,
                  std::vector<float>* dist2, const std::vector<uint8_t>* removed = nullptr) const;
  // Every active point within radius of (qu, qv).
  void Radius(float qu, float qv, float radius, std::vector<uint32_t>* out) const;

  double Cell() const { return cell_; }
  int Nx() const { return nx_; }
  int Ny() const { return ny_; }
  // Grid cell (column, row) of a position, clamped to the grid (inline: the visibility passes
  // call it for every point).
  void CellOf(float u, float v, int* cx, int* cy) const {
    *cx = std::clamp(static_cast<int>(std::floor((u - u0_) / cell_)), 0, nx_ - 1);
    *cy = std::clamp(static_cast<int>(std::floor((v - v0_) / cell_)), 0, ny_ - 1);
  }
  // Linear cell index (row-major) of a position, clamped to the grid.
  size_t CellIndex(float u, float v) const {
    int cx, cy;
    CellOf(u, v, &cx, &cy);
    return static_cast<size_t>(cy) * nx_ + cx;
  }
  // Number of active points in cell (cx, cy).
  uint32_t Count(int cx, int cy) const {
    const size_t c = static_cast<size_t>(cy) * nx_ + cx;
    return start_[c + 1] - start_[c];
  }
  // Cell c (row-major) holds CellOrder()[Start(c)] .. CellOrder()[Start(c + 1) - 1]; the cells
  // of one row are consecutive, so a run of cells in a row is one contiguous range.
  uint32_t Start(size_t c) const { return start_[c]; }
  // Image-plane position of the low edge of column cx / row cy (cell assignment rounds in
  // float: points may sit up to ~1e-4 px outside their cell's exact bounds).
  double CellU0(int cx) const { return u0_ + cx * cell_; }
  double CellV0(int cy) const { return v0_ + cy * cell_; }
  // Active point indices in cell order: queries issued in this order touch memory in order.
  // Empty for a permuted grid, whose cell order is the identity.
  const std::vector<uint32_t>& CellOrder() const { return items_; }

 private:
  // Layout (cell, origin, counts) of `other` over new coordinate arrays; items and coordinates
  // are left to the caller.
  ImageKnn(const ImageKnn& other, const std::vector<float>& u, const std::vector<float>& v)
      : u_(u), v_(v), cell_(other.cell_), u0_(other.u0_), v0_(other.v0_), nx_(other.nx_),
        ny_(other.ny_), start_(other.start_) {}

  const std::vector<float>& u_;
  const std::vector<float>& v_;
  double cell_;
  float u0_, v0_;
  int nx_, ny_;
  std::vector<uint32_t> start_, items_;
  // Coordinates in cell order (cache-friendly candidate scans): own copies, or, for a permuted
  // grid, u_ and v_ themselves (already in cell order).
  std::vector<float> su_, sv_;
  bool permuted_ = false;  // items_ is then the identity, not stored
  uint32_t Item(uint32_t s) const { return permuted_ ? s : items_[s]; }
  const float* SortedU() const { return permuted_ ? u_.data() : su_.data(); }
  const float* SortedV() const { return permuted_ ? v_.data() : sv_.data(); }
};

// Brute-force reference (tests).
void BruteKnn(const std::vector<float>& u, const std::vector<float>& v,
              const std::vector<uint32_t>& active, uint32_t i, int k, std::vector<float>* dist2);

}  // namespace dimkit::gt
