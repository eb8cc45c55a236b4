// Choosing query views and the range of values to search.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/terrain.h"
#include "core/point_cloud.h"
#include "core/raster.h"

namespace dimkit::matching {

struct ViewSelectionOptions {
  int count = 4;                // queries chosen automatically (at most)
  double min_base_to_height = 0.05;  // B/H window: below, depth is ill-conditioned;
  double max_base_to_height = 0.6;   // above, the images look too different
  double min_overlap = 0.2;     // share of the reference seen by the query
  void Check() const;
};

struct ViewCandidate {
  int index = -1;               // in the list given
  double overlap = 0;           // share of a 16 x 16 grid of reference pixels, at the mid value
  double base_to_height = 0;    // 2 tan(angle / 2) between the lines of sight at the centre
  bool chosen = false;
  std::string reason;           // why not chosen
  nlohmann::json ToJson(const std::string& id) const;
};

// Overlap and B/H of one query at `value` (depth or height of the reference).
ViewCandidate Describe(const Camera& ref, const Camera& query, double value);

// Ranks every candidate: those within the B/H window and above the overlap, by overlap x
// B/H-closeness to 0.3, best first; at most options.count chosen. All are returned, chosen
// first, with a reason for the others.
std::vector<ViewCandidate> ChooseViews(const Camera& ref, const std::vector<const Camera*>& others,
                                       double value, const ViewSelectionOptions& options);

// The world box of a Lidar cloud for the search range: x, y bounds of the points, z between the
// 0.1st and 99.9th percentiles (outliers above roofs and below ground are in every delivery and
// in header bounds too), widened by 5 % of that span. Classes 7 and 18 (noise) are skipped; at
// most ~4 M points are read, evenly strided by the stream's expected count. nullopt when empty.
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> RobustCloudBox(PointStream* stream);

// Depths / heights of the reference spanned by a world box (the 8 corners projected), widened
// by 2 %; nullopt when fewer than one corner projects.
// The range of values (heights for RPC, depths for pinhole) of the terrain `dem` under a 9 x 9
// grid of `ref`'s pixels, +- margin metres. InputError naming the DEM when it does not cover
// every grid pixel.
std::pair<double, double> ValueRangeFromTerrain(const Camera& ref, const Terrain& dem, double margin);

std::optional<std::pair<double, double>> ValueRangeFromBox(const Camera& ref,
                                                           const Eigen::Vector3d& lo,
                                                           const Eigen::Vector3d& hi);

// Depths / heights from SIFT matches between the reference and each query (ratio test 0.75),
// triangulated with the known cameras and kept when they reproject within 2 px: the 1st to 99th
// percentile over all pairs, widened by max(50 % of that span, 15 % of the median value) on each
// side, since matches gather on textured ground and miss most roofs (on the default scene the
// 2nd-98th percentiles of 3700 matches missed the highest 3 % of the true depths). InputError when
// fewer than 20 matches survive; *matches receives the count.
struct MatchView {
  const Image8* image;
  const Camera* camera;
};
std::pair<double, double> ValueRangeFromMatches(const MatchView& ref,
                                                const std::vector<MatchView>& queries,
                                                const std::string& what, int* matches = nullptr);

}  // namespace dimkit::matching
