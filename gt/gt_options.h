// Options of every GT stage. Each field: default + one line; Check() throws InputError naming
// the option (as the command line spells it).
#pragma once

#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace dimkit::gt {

// How export-pairs resamples a GT depth map into the rectified geometry.
enum class DepthResample {
  kNearest,     // the native pixel nearest to the position
  kDepthAware,  // bilinear where the 4 neighbours are valid and agree, else nearest
};
std::string ToString(DepthResample r);                   // "nearest" | "depth-aware"
DepthResample ParseDepthResample(const std::string& s);

struct ReprojectOptions {
  double margin_px = 16;            // keep points this far outside the image: border points
                                    // need whole neighbourhoods (K = 27 spans ~3 point spacings)
  std::set<int> drop_classes = {7, 18};  // LAS classes removed first (7, 18 = noise)
  bool remove_outliers = false;     // PCL statistical outlier removal before anything else
  int outlier_neighbours = 16;      //   its k
  double outlier_sigma = 3.0;       //   and its standard-deviation multiplier
  void Check() const;
};

struct VisibilityOptions {
  int k = 27;                       // image-plane neighbours (the point itself excluded)
  double v_threshold = 0.76;        // Biasutti et al. 2019: keep when V >= V_th
  int max_iterations = 10;          // passes on the survivors (stop early when none is removed)
  // dimkit's guards (docs/gt.md): V is applied only when the neighbourhood's sorted ranges
  // show a gap > gap_m in front of the point, and when the points in front of that gap surround
  // it in the image plane (largest angular gap < surround_deg).
  double gap_m = 0.2;
  double surround_deg = 220;
  // ... or when a point in front of that gap lies within this many pixels of it, surrounding or
  // not (0 = off): a nearer surface through the same pixel neighbourhood covers it.
  double near_front_px = 1.5;
  bool guards = true;               // false = Biasutti's score alone (for comparisons)
  // 2.5-D walls (docs/gt.md), after the passes: airborne Lidar samples roofs, not facades, yet
  // facades hide the ground behind them. Every roof-edge point stands on a vertical column; a
  // point whose pixel lies on a column's image where the column is higher than the point by
  // more than gap_m is behind that wall. Vegetation (LAS classes 3-5) stands on no column.
  bool walls = true;
  double wall_min_height_m = 1.0;   // an edge: something this much lower next to the point, toward the column's foot
  void Check() const;
};

struct SelectionOptions {
  int window_radius_px = 1;         // discontinuity window: (2 r + 1)^2 pixels
  double front_tolerance_m = 0.3;   // a point this far behind the window's nearest is "behind"
  double max_incidence_deg = 75;    // surfaces up to this tilt keep their depth slope
  void Check() const;
};

struct DensifyOptions {
  double max_edge_px = 0;           // longest triangle edge; 0 = 3 x mean point spacing
  double max_incidence_deg = 80;    // steeper depth change along an edge = a discontinuity
  double jump_tolerance_m = 0.15;   // plus this, for noise
  double min_angle_deg = 3;         // smaller angle = sliver, rejected
  // Long triangles and slivers without a jump fill only their pixels within this many mean point
  // spacings of a vertex (0 = not at all: on the default scene 0.75 adds 0.5 % coverage and
  // 0.1 % of pixels off by more than 0.5 m, near thin objects between two ground points).
  double rim_spacings = 0;
  // Triangles across a depth discontinuity fill their pixels within this many mean point
  // spacings of a vertex with that vertex's value (0 = not at all). Between the last roof point
  // and the first ground point the true edge is unknown; the nearest point's surface is the
  // unbiased guess, and this close to a point it is right nearly always: on the default scene
  // 0.35 adds 0.7 % coverage (reaching 95 % on every view) for 0.1 % more pixels off by more
  // than 0.5 m (docs/gt.md).
  double edge_fill_spacings = 0.35;
  void Check() const;
};

struct GtOptions {
  ReprojectOptions reproject;
  VisibilityOptions visibility;
  SelectionOptions selection;
  DensifyOptions densify;
  void Check() const;
  nlohmann::json ToJson() const;
};

}  // namespace dimkit::gt
