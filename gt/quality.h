// The quality of a GT depth map against the exact truth of a synthetic scene (`dimkit gt
// --report`): how many hidden Lidar points the visibility filter removed and visible ones it kept
// (through the true camera), the dense GT's NMAD and coverage, and the same figures for a naive
// z-buffer (nearest point per pixel, no visibility filter) as the peer.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/raster.h"
#include "gt/gt_options.h"
#include "gt/pipeline.h"

namespace dimkit::gt {

// Figures of one image's dense GT against the truth.
struct DenseFigures {
  double nmad_m = 0;            // NMAD (core/statistics.h) of (GT - truth) over Lidar-seen pixels
  double over_half_m_pct = 0;   // % of valid GT pixels with |GT - truth| > 0.5 m
  double coverage_pct = 0;      // % of Lidar-seen pixels with a valid GT
  int64_t valid = 0;
};

struct GtQuality {
  // Points that project into the image: hidden = > 0.2 m behind the true surface, visible =
  // within 0.1 m of it (through the true camera).
  int64_t hidden = 0, hidden_removed = 0, visible = 0, visible_kept = 0;
  int64_t sparse_selected = 0, sparse_hidden = 0;      // after selection
  int64_t zbuffer_selected = 0, zbuffer_hidden = 0;    // naive z-buffer (no visibility filter)
  DenseFigures dense, zbuffer_dense;
  bool oblique = false;
  bool rpc = false;
  std::string View() const { return rpc ? "rpc" : oblique ? "oblique" : "nadir"; }
  double HiddenRemovedPct() const { return hidden ? 100.0 * hidden_removed / hidden : 100; }
  double VisibleKeptPct() const { return visible ? 100.0 * visible_kept / visible : 100; }
  nlohmann::json ToJson() const;
};

// The exact truth of one image: its true camera, depth (or height) map and the mask of pixels
// whose surface the Lidar sampled, all of `camera`'s size.
struct ImageTruth {
  const Camera* camera = nullptr;
  const DepthMap* depth = nullptr;
  const Mask* lidar_seen = nullptr;
};

// `g` made with `camera` (the possibly perturbed one) and `options`, against the truth.
GtQuality EvaluateGtAgainstTruth(const ImageGt& g, const Camera& camera, const ImageTruth& truth,
                                 const GtOptions& options);

nlohmann::json QualityReportJson(const std::vector<std::pair<std::string, GtQuality>>& q);
std::string QualityReportMarkdown(const std::vector<std::pair<std::string, GtQuality>>& q);

}  // namespace dimkit::gt
