// Exact K nearest neighbours in the image plane, on a uniform grid of cells (counting sort,
// ring search). Equal to brute-force planar K-NN (tests check it); neighbours are returned by
// increasing distance, the query point itself excluded.
#pragma once

#include <cstdint>
#include <vector>

namespace dimkit::gt {

class ImageKnn {
 public:
  // Points (u[i], v[i]) for the indices in `active` (all points when empty). `cell` in pixels;
  // 0 chooses it from the density (about 4 points per cell).
  ImageKnn(const std::vector<float>& u, const std::vector<float>& v,
           const std::vector<uint32_t>& active, double cell = 0);

  // The k nearest active points to active point `i` (an index into u/v), excluding i.
  // `out` receives indices, `dist2` their squared distances. Thread-safe.
  void Query(uint32_t i, int k, std::vector<uint32_t>* out, std::vector<float>* dist2) const;
  // The same for an arbitrary position (nothing excluded).
  void QueryPoint(float qu, float qv, int k, uint32_t exclude, std::vector<uint32_t>* out,
                  std::vector<float>* dist2) const;
  // Every active point within radius of (qu, qv).
  void Radius(float qu, float qv, float radius, std::vector<uint32_t>* out) const;

  double Cell() const { return cell_; }

 private:
  const std::vector<float>& u_;
  const std::vector<float>& v_;
  double cell_;
  float u0_, v0_;
  int nx_, ny_;
  std::vector<uint32_t> start_, items_;
};

// Brute-force reference (tests).
void BruteKnn(const std::vector<float>& u, const std::vector<float>& v,
              const std::vector<uint32_t>& active, uint32_t i, int k, std::vector<float>* dist2);

}  // namespace dimkit::gt
