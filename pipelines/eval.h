// dimkit eval --pred P --gt G --gsd M: the metrics of one prediction against ground truth
// (eval/metrics.h, docs/metrics.md), overall and by mask, with the eval JSON and optional error
// map, hillshade and histogram written together. With `dsm`, two DSMs compared on a map grid
// instead: datums converted, Nuth & Kaab co-registration, metrics by slope class (docs/dsm.md).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/radiometry.h"
#include "eval/dsm_coregistration.h"
#include "eval/masks.h"
#include "eval/metrics.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct EvalOptions {
  std::string pred, gt;
  std::string json_out, error_map, histogram_csv, hillshade;  // outputs; "" = not written
  std::string image;  // the reference image, for the textureless auto mask
  std::string label;  // default: the prediction's file stem
  std::vector<std::string> masks;  // [NAME=]PATH
  std::vector<std::string> tags;   // KEY=VALUE, copied into the JSON
  eval::EvalOptions options;
  bool auto_masks = false;
  eval::AutoMaskOptions auto_mask;
  std::optional<double> error_range;  // of the error map; default: the inlier threshold
  RadiometryOptions radiometry;       // of --image
  // dsm: DSM against a reference DSM on a map grid (docs/dsm.md).
  bool dsm = false;
  bool no_coregister = false;
  std::string pred_heights = "same", gt_heights = "same";  // ellipsoid, geoid or same
  std::string geoid;     // the geoid grid converting between them
  std::string diff_out;  // the corrected difference pred - gt, GeoTIFF
  std::string grid = "auto";  // the grid compared on: gt, pred, or auto
  std::vector<double> slope_classes = {0, 5, 10, 25, 45};  // bounds, percent of slope
  eval::NuthKaabOptions nuth_kaab;
  void Check() const;
  nlohmann::json ToJson() const;
};

struct EvalResult {
  eval::EvalResult metrics;
  eval::EvalOptions options;  // as applied (gsd filled in for DSMs, mask_min 1 there)
  std::vector<std::string> header;  // the lines Brief() prints before the metrics
  nlohmann::json json;              // the eval JSON (docs/metrics.md)
  std::string Brief() const;
  nlohmann::json ToJson() const { return json; }
};

EvalResult RunEval(const EvalOptions& options, const Log& log = {});

// The DSM comparison (options.dsm); RunEval calls it.
EvalResult RunEvalDsm(const EvalOptions& options, const Log& log = {});

// {"KEY": "VALUE", ...} of KEY=VALUE tags; InputError for anything else.
nlohmann::json ParseTags(const std::vector<std::string>& tags);

// The histogram of a metrics block as CSV (bin_start, bin_end, count, percent, cumulative).
std::string HistogramCsv(const eval::Metrics& metrics);

}  // namespace dimkit::pipelines
