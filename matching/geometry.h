// Geometry of the sweep: pyramid cameras, depth / height / disparity hypotheses and the warps
// that take a reference pixel to a query pixel under one hypothesis.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "matching/options.h"
#include "matching/similarity.h"

namespace dimkit::matching {

// Camera of pyramid level with factor s = 2^k: level pixel (u, v) is full-resolution pixel
// ((u + 0.5) s - 0.5, (v + 0.5) s - 0.5); size ceil(W / s) x ceil(H / s), the size of
// DownsampleHalf applied k times. Pinhole cameras stay PinholeCameras (scaled intrinsics);
// others are wrapped.
std::unique_ptr<Camera> ScaleCamera(const Camera& camera, int s);
int LevelSize(int full, int s);  // ceil(full / s), what k halvings give

// The hypotheses of one level: uniform in the sweep parameter t (1 / depth for a pinhole
// reference, height for RPC, disparity in level pixels for a rectified pair).
struct Hypotheses {
  enum class Kind { kInverseDepth, kHeight, kDisparity };
  Kind kind = Kind::kInverseDepth;
  double first = 0, step = 1;  // t_i = first + i step
  int count = 0;
  double Param(double i) const { return first + i * step; }
  // Depth (metres), height (metres) or disparity (level pixels) of fractional index i.
  double Value(double i) const;
  // Fractional index of a value (inverse of Value).
  double Index(double value) const;
};

// Hypotheses over values [vmin, vmax] (depths or heights, metres) for a reference and its
// queries at one level, spaced so that no query pixel moves more than options.step_px between
// two hypotheses, measured on a grid of reference pixels. InputError on an empty range or
// when the count exceeds options.max_hypotheses.
Hypotheses MakeHypotheses(const Camera& ref, const std::vector<const Camera*>& queries,
                          double vmin, double vmax, const HypothesisOptions& options);

// Largest query-pixel displacement between values a and b over a 9 x 9 grid of reference pixels
// (pixels whose projection fails are skipped; 0 when none projects).
double MaxPixelMotion(const Camera& ref, const Camera& query, double a, double b);

// Where a reference pixel lands in one query under one hypothesis.
class PairWarp {
 public:
  enum class Kind { kShift, kHomography, kGrid };
  // Rectified pair: (x, y) -> (x - d, y).
  static PairWarp Shift();
  // Any camera pair; a homography when both are pinhole without distortion and the reference
  // hypotheses are depths, else a grid of exact projections every grid_step pixels (on a lattice
  // fixed to the image, so a pixel's warp does not depend on the tile it is computed in).
  // `origin`: the reference pixels given to Map and Exact are (x + origin_x, y + origin_y) of
  // `ref`'s image (a tile of it, matched on its own, maps exactly as the whole would).
  PairWarp(const Camera* ref, const Camera* query, int grid_step, int origin_x = 0, int origin_y = 0);

  Kind kind() const { return kind_; }
  // Query coordinates of the reference pixels [x0, x0 + w) x [y0, y0 + h) for the hypothesis
  // whose Value() is `value`, row-major into mu / mv; NaN where the projection fails.
  void Map(double value, int x0, int y0, int w, int h, float* mu, float* mv) const;
  // Rectified pairs at a whole disparity: the samples are the query's own pixels, so they are
  // copied rather than interpolated (exactly what SampleBilinear would give). Returns false,
  // doing nothing, for other warps and fractional values. Channel c into out[c * rw * rh + i].
  bool SampleIntegerShift(const PlanarImage& src, double value, int x0, int y0, int w, int h,
                          float* out, uint8_t* valid) const;
  // Exact query position of one pixel (for tests and the grid nodes).
  bool Exact(double value, double x, double y, double* uq, double* vq) const;

 private:
  PairWarp() = default;
  // Map by kind; the homography and the grid take image pixels (origin added).
  void MapShift(double value, int x0, int y0, int w, int h, float* mu, float* mv) const;
  void MapHomography(double value, int x0, int y0, int w, int h, float* mu, float* mv) const;
  // Exact projections at lattice nodes, bilinear in between.
  void MapGrid(double value, int x0, int y0, int w, int h, float* mu, float* mv) const;
  Kind kind_ = Kind::kShift;
  const Camera* ref_ = nullptr;
  const Camera* query_ = nullptr;
  int step_ = 16;
  int origin_x_ = 0, origin_y_ = 0;
  Eigen::Matrix3d a_;  // homography A + b e3^T / z
  Eigen::Vector3d b_;
  std::vector<int> lattice_x_, lattice_y_;  // grid nodes (columns, rows)
  std::vector<double> rays_;                // pinhole reference: X = C + depth * ray per node
};

}  // namespace dimkit::matching
