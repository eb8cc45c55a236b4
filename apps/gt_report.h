// `dimkit gt` as a library call, and its comparison against exact truth (synthetic scenes).
#pragma once

#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "gt/gt_options.h"
#include "gt/pipeline.h"

namespace dimkit::apps {

struct GtRunArgs {
  std::string scene, out, images, truth;
  bool report = false;
  bool all_tiles = false;  // read every Lidar file for every image (no selection by bounds)
  gt::GtOptions options;
};

// Figures of one image's GT against the truth of a synthetic scene.
struct DenseFigures {
  double nmad_m = 0;            // NMAD of (GT - truth) over Lidar-seen pixels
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

struct GtRunSummary {
  std::vector<std::pair<std::string, GtQuality>> quality;  // with --report
};

// Results and progress lines to `out`, warnings (e.g. an image no Lidar point reaches) to `err`.
GtRunSummary RunGt(const GtRunArgs& args, std::ostream& out, std::ostream& err);

// The truth folder of a scene: `explicit_dir` if given, else <manifest dir>/truth, else the
// manifest's own folder when it is called "truth" (truth/scene.json). "" when none.
std::string FindTruth(const std::string& scene, const std::string& explicit_dir);

GtQuality EvaluateGtAgainstTruth(const gt::ImageGt& g, const Camera& camera,
                                 const std::string& truth_dir, const std::string& id,
                                 const std::string& crs, const gt::GtOptions& options);

nlohmann::json QualityReportJson(const std::vector<std::pair<std::string, GtQuality>>& q);
std::string QualityReportMarkdown(const std::vector<std::pair<std::string, GtQuality>>& q);

std::string HashFile(const std::string& path);

}  // namespace dimkit::apps
