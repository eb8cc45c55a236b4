// The geometry of a pair of views that view selection rests on, defined once for match, fuse and
// export-pairs.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "core/camera.h"

namespace dimkit {

// The point `cam` sees at pixel (u, v) and `value` (depth, or height for RPC), and the unit
// direction of its line of sight there (towards larger values); false where either is undefined.
bool LineOfSight(const Camera& cam, double u, double v, double value, Eigen::Vector3d* point,
                 Eigen::Vector3d* direction);

// B/H of a pair at the point `ref` sees at (u, v, value): 2 tan(angle / 2), the angle between
// the two lines of sight through that point (for a symmetric pair, baseline over distance).
// nullopt when the point does not project into the query's geometry.
std::optional<double> BaseToHeight(const Camera& ref, const Camera& query, double u, double v, double value);

// The one rule that qualifies a candidate view or pair: why it fails the window ("" when it
// passes), the overlap tested first, then B/H.
std::string ViewRejection(double overlap, double base_to_height, double min_overlap, double min_base_to_height,
                          double max_base_to_height);

// What ranks qualified candidates: overlap, discounted as B/H strays from 0.3 (depth well
// conditioned, images still alike).
double ViewScore(double overlap, double base_to_height);

}  // namespace dimkit
