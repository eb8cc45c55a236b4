// Metrics of a predicted raster against ground truth, exactly as the metric definitions of the
// specification (docs/metrics.md): MAE, sigma, NMAD, D_x*GSD, completeness...
//
// Inputs stream by row blocks (RasterSource), so a 20000 x 20000 pair needs only the inlier
// errors in memory (4 bytes each) plus one block of each input. Medians use nth_element on
// that buffer, never a full sort.
#pragma once

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/raster.h"
#include "core/raster_source.h"

namespace dimkit::eval {

struct EvalOptions {
  double gsd = 0;                      // ground sampling distance, metres (or px): required
  double threshold = 1.5;              // inlier threshold t, in the rasters' units
  std::vector<double> multipliers = {1, 1.5, 2, 3, 5};  // D_x for x * gsd
  double gt_scale = 1;                 // stored values are divided by these (PNG disparities)
  double pred_scale = 1;
  bool zero_invalid = false;           // a stored 0 means "no data" (PNG / integer inputs)
  double mask_min = 1;                 // a mask pixel is used where its value >= mask_min
  int block_rows = 256;                // rows read per block
  // Throws InputError naming the flag.
  void Check() const;
};

// The one "clean" rule of every input value: a stored value that is not finite, or 0 with
// zero_invalid, is invalid (NaN); any other is divided by its scale. Evaluate applies it to
// what it reads; whoever resamples or draws a raster applies it first (CleanRaster), so that a
// "no data" 0 never enters a bilinear neighbourhood.
inline float CleanValue(float v, double scale, bool zero_invalid) {
  if (!std::isfinite(v) || (zero_invalid && v == 0)) return kInvalidDepth;
  return scale == 1 ? v : static_cast<float>(v / scale);
}
void CleanRaster(RasterF* raster, double scale, bool zero_invalid);

// The statistics over the inliers I (null when N_I = 0) and the counts over E.
struct Metrics {
  int64_t n_evaluated = 0, n_inliers = 0, n_predicted = 0;
  std::optional<double> mae, sigma, sigma_abs, bias, median, nmad, rmse;
  std::vector<double> d;               // per multiplier, percent of N_E
  double completeness = 0, coverage = 0;
  // |e| over I in bins of gsd / 4 from 0 to t; cumulative = running sum / N_E, percent.
  double bin_width = 0;
  std::vector<int64_t> histogram;
  std::vector<double> cumulative;

  nlohmann::json ToJson(const EvalOptions& options) const;
  // One screen: "mae 0.042  sigma ... completeness 97.3 %".
  std::string Brief(const EvalOptions& options) const;
};

// "1" for 1.0, "1.5" for 1.5: the key suffix of d_<x>.
std::string MultiplierKey(double x);

struct NamedMask {
  std::string name;
  RasterSource* source = nullptr;  // nullptr = every pixel
};

struct EvalResult {
  // In the order given; the first is the headline ("metrics" in the JSON).
  std::vector<std::pair<std::string, Metrics>> by_mask;
  const Metrics& Headline() const { return by_mask.front().second; }
  // The metrics part of an eval JSON (docs/metrics.md): gsd, inlier_threshold, multipliers,
  // metrics, mask, by_mask (when masks were named), histogram.
  nlohmann::json ToJson(const EvalOptions& options, bool named_masks) const;
  // One screen of text: a line block per mask.
  std::string Brief(const EvalOptions& options) const;
};

// Evaluates pred against gt over each mask in one pass. Sizes must match (InputError naming
// both inputs). Fails with InputError when a mask evaluates no pixel at all (N_E = 0).
EvalResult Evaluate(RasterSource& pred, RasterSource& gt, const std::vector<NamedMask>& masks,
                    const EvalOptions& options);

// Reference implementation on whole in-memory vectors with full sorts, written from the
// definitions alone; tests compare Evaluate against it.
Metrics EvaluateNaive(const std::vector<float>& pred, const std::vector<float>& gt,
                      const std::vector<float>* mask, const EvalOptions& options);

}  // namespace dimkit::eval
