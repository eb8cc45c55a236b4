// Options of every matching stage. Each field: default + one line; Check() throws InputError
// naming the option as the command line spells it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace dimkit::matching {

// How the per-query similarities of one pixel and hypothesis become one similarity.
enum class Aggregation {
  kMean,   // mean over the queries that have a similarity (MV-DeepSimNets)
  kBestK,  // mean of the k highest: a query that does not see the surface cannot spoil it
};
std::string ToString(Aggregation a);
Aggregation ParseAggregation(const std::string& s);  // "mean" | "best-k"

// The similarity the sweep averages over the queries: NCC, or a learned network's (cosine of its
// feature vectors, or its decision MLP).
enum class SimilarityKind { kNcc, kCosine, kMlp };
std::string ToString(SimilarityKind k);              // "ncc" | "cosine" | "mlp"
SimilarityKind ParseSimilarityKind(const std::string& s);

// The geometry a learned network sees each pair in (NCC always runs in the native geometry).
enum class PriorKind { kNone, kEpipolar, kHomography };
std::string ToString(PriorKind p);                   // "none" | "epipolar" | "homography"
PriorKind ParsePriorKind(const std::string& s);

// Turning a pair in its prior so that parallax runs along rows: by the parallax's direction, or
// not at all, or by a quarter turn always.
enum class Rotate { kAuto, kNone, kQuarter };
std::string ToString(Rotate r);                      // "auto" | "0" | "90"
Rotate ParseRotate(const std::string& s);

// How `dimkit mosaic` joins the tiles of a tiled match (matching/mosaic.h).
enum class Blend {
  kCore,     // each pixel from the tile that owns it
  kFeather,  // valid values weighted by their distance into each tile's region, over its margin
};
std::string ToString(Blend b);                       // "core" | "feather"
Blend ParseBlend(const std::string& s);

// InputError unless `scale` (--learned-from-scale) is a power of two.
void CheckLearnedFromScale(int scale);

struct SimilarityOptions {
  SimilarityKind kind = SimilarityKind::kNcc;
  std::string model;           // model.json of a learned similarity (kCosine, kMlp)
  int learned_from_scale = 4;  // learned at the levels of scale 1/N and finer (a power of two);
                               // coarser levels use NCC, which is as good there and much faster
  bool Learned() const { return kind != SimilarityKind::kNcc; }
  void Check() const;
};

struct NccOptions {
  int radius = 2;            // window (2 r + 1)^2: 5x5 by default (--window 5)
  double min_std = 0.5;      // grey-level std (DN, 8-bit scale) below which a window is flat
  void Check() const;
};

struct SweepOptions {
  Aggregation aggregation = Aggregation::kMean;
  int best_k = 2;            // k of best-k (fewer valid queries: their mean)
  int tile = 64;             // tile side, pixels: a tile's cost slice stays in cache
  int grid_step = 16;        // node spacing of the interpolated warp grids (non-homography warps)
  // The similarities' fast paths (PairSimilarity::ComputeWarped); off = the plain sampled-plane
  // path everywhere (the reference the fast paths are tested against).
  bool fast_paths = true;
  void Check() const;
};

struct SgmOptions {
  int paths = 8;             // 8 or 16
  // Penalties, cost units (cost in [0, 1]). NCC costs of neighbouring hypotheses differ little:
  // weak penalties let the noise through. Measured (docs/matching.md) on three kinds of data:
  // against 0.4 / 1.5 / gamma 12, the real WorldView-3 tiles of US3D go from 40.5 to 32.1 % bad
  // > 3 px (SGBM 39.6 %), the default scene's MAE drops on every view, Middlebury venus improves
  // on every mask and tsukuba stays ahead of SGBM on every mask (disc > 1 px 15.2 -> 17.4 %).
  double p1 = 0.6;           // a one-step change
  double p2 = 2.0;           // a larger jump (<= 2: the uint16 sums of 16 paths stay in range)
  bool adaptive_p2 = true;   // P2 / (1 + |dI| / p2_gamma) along each path, at least P1
  // Grey-level difference (DN, on the 0-255 scale of the radiometry) that halves P2. 12 relaxed
  // P2 on every texture edge of satellite images (whose neighbouring pixels differ by 10-20 DN
  // on roofs and roads): 48 keeps it for the object edges.
  double p2_gamma = 48;
  double uniqueness = 0.0;   // reject when best > (1 - u) x second best (0 = off)
  bool subpixel = true;      // parabola through the aggregated costs at d - 1, d, d + 1
  void Check() const;
};

// Window aggregation of a point-wise (learned) similarity's costs before SGM
// (matching/cost_filter.h); NCC pools over its own window and is never filtered.
// The defaults were chosen on the real training split (bench/real_stereo_bench --train, v3
// cosine), by the mean over its three datasets of bad > 1 px: 5 x 5 and gamma 20 gave 29.35 %
// against 29.71 % without, 29.46 at 7 x 7 and 29.80 at 9 x 9 (wider windows help Middlebury and
// WorldView-3 and hurt KITTI). Measured on the held-out pairs in docs/training.md.
struct CostFilterOptions {
  int radius = 2;            // window (2 r + 1)^2; 0 = off (--learned-window 2 r + 1)
  double gamma = 20;         // grey-level difference (DN, 0-255) that weighs a neighbour 1/e; 0 = box
  void Check() const;
};

struct PyramidOptions {
  int levels = 5;            // R/16, R/8, R/4, R/2, R: the coarsest searches the full range
  int min_side = 48;         // fewer levels when the coarsest image's short side would be smaller
  int envelope_steps = 7;    // a: the finer envelope is [min - a, max + a] hypothesis steps
  int envelope_radius = 3;   // p: ... over a (2 p + 1)^2 neighbourhood of the coarser result
  void Check() const;
};

struct HypothesisOptions {
  double step_px = 1.0;      // no query pixel moves more than this between two hypotheses
  int max_hypotheses = 4096; // guard against absurd ranges
  void Check() const;
};

struct MatchOptions {
  NccOptions ncc;
  SweepOptions sweep;
  SgmOptions sgm;
  CostFilterOptions learned_filter;
  PyramidOptions pyramid;
  HypothesisOptions hypotheses;
  double lr_tolerance = 1.0; // stereo: left-right check tolerance in pixels (< 0 = no check)
  bool fill_holes = false;   // stereo: fill rejected pixels from the farther side (background)
  void Check() const;
  nlohmann::json ToJson() const;
};

}  // namespace dimkit::matching
