#include "gt/gt_options.h"

#include <cmath>

#include "core/error.h"

namespace dimkit::gt {

std::string ToString(DepthResample r) { return r == DepthResample::kNearest ? "nearest" : "depth-aware"; }

DepthResample ParseDepthResample(const std::string& s) {
  if (s == "nearest") return DepthResample::kNearest;
  if (s == "depth-aware") return DepthResample::kDepthAware;
  throw InputError(StrCat("--resample: expected nearest or depth-aware, got '", s, "'"));
}

void ReprojectOptions::Check() const {
  DIMKIT_REQUIRE(margin_px >= 0 && margin_px <= 100, "--margin: expected 0 to 100 pixels, got ", margin_px);
  DIMKIT_REQUIRE(outlier_neighbours >= 2 && outlier_neighbours <= 200,
                 "--outlier-k: expected 2 to 200, got ", outlier_neighbours);
  DIMKIT_REQUIRE(outlier_sigma > 0, "--outlier-sigma: expected a positive number");
  for (int c : drop_classes)
    DIMKIT_REQUIRE(c >= 0 && c <= 255, "--drop-classes: expected LAS classes 0 to 255, got ", c);
}

void VisibilityOptions::Check() const {
  DIMKIT_REQUIRE(k >= 3 && k <= 256, "--k: expected 3 to 256 neighbours, got ", k);
  DIMKIT_REQUIRE(v_threshold > 0 && v_threshold < 1, "--v-threshold: expected a value in (0, 1), got ", v_threshold);
  DIMKIT_REQUIRE(max_iterations >= 0 && max_iterations <= 100, "--max-iterations: expected 0 to 100, got ", max_iterations);
  DIMKIT_REQUIRE(gap_m >= 0, "--gap: expected metres >= 0, got ", gap_m);
  DIMKIT_REQUIRE(surround_deg > 0 && surround_deg <= 360, "--surround: expected (0, 360] degrees, got ", surround_deg);
  DIMKIT_REQUIRE(near_front_px >= 0 && near_front_px <= 10, "--near-front: expected 0 to 10 pixels, got ", near_front_px);
  DIMKIT_REQUIRE(wall_min_height_m > 0, "--wall-min-height: expected metres > 0, got ", wall_min_height_m);
}

void SelectionOptions::Check() const {
  DIMKIT_REQUIRE(window_radius_px >= 0 && window_radius_px <= 10, "--window: expected 0 to 10 pixels, got ", window_radius_px);
  DIMKIT_REQUIRE(front_tolerance_m >= 0, "--front-tolerance: expected metres >= 0");
  DIMKIT_REQUIRE(max_incidence_deg >= 0 && max_incidence_deg < 90, "--max-incidence: expected [0, 90) degrees");
}

void DensifyOptions::Check() const {
  DIMKIT_REQUIRE(max_edge_px >= 0, "--max-edge: expected pixels >= 0 (0 = automatic)");
  DIMKIT_REQUIRE(max_incidence_deg >= 0 && max_incidence_deg < 90, "--max-edge-incidence: expected [0, 90) degrees");
  DIMKIT_REQUIRE(jump_tolerance_m >= 0, "--jump-tolerance: expected metres >= 0");
  DIMKIT_REQUIRE(min_angle_deg >= 0 && min_angle_deg < 60, "--min-angle: expected [0, 60) degrees");
  DIMKIT_REQUIRE(rim_spacings >= 0 && rim_spacings <= 3, "--rim: expected 0 to 3 point spacings, got ", rim_spacings);
  DIMKIT_REQUIRE(edge_fill_spacings >= 0 && edge_fill_spacings <= 1, "--edge-fill: expected 0 to 1 point spacings, got ",
                 edge_fill_spacings);
}

void GtOptions::Check() const {
  reproject.Check();
  visibility.Check();
  selection.Check();
  densify.Check();
}

nlohmann::json GtOptions::ToJson() const {
  return {{"reproject", {{"margin_px", reproject.margin_px}, {"drop_classes", reproject.drop_classes},
                         {"remove_outliers", reproject.remove_outliers},
                         {"outlier_neighbours", reproject.outlier_neighbours},
                         {"outlier_sigma", reproject.outlier_sigma}}},
          {"visibility", {{"k", visibility.k}, {"v_threshold", visibility.v_threshold},
                          {"max_iterations", visibility.max_iterations}, {"gap_m", visibility.gap_m},
                          {"surround_deg", visibility.surround_deg}, {"near_front_px", visibility.near_front_px}, {"guards", visibility.guards},
                          {"walls", visibility.walls}, {"wall_min_height_m", visibility.wall_min_height_m}}},
          {"selection", {{"window_radius_px", selection.window_radius_px},
                         {"front_tolerance_m", selection.front_tolerance_m},
                         {"max_incidence_deg", selection.max_incidence_deg}}},
          {"densify", {{"max_edge_px", densify.max_edge_px}, {"max_incidence_deg", densify.max_incidence_deg},
                       {"jump_tolerance_m", densify.jump_tolerance_m}, {"min_angle_deg", densify.min_angle_deg},
                       {"rim_spacings", densify.rim_spacings},
                       {"edge_fill_spacings", densify.edge_fill_spacings}}}};
}

}  // namespace dimkit::gt
