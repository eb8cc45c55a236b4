#include "core/view_geometry.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

namespace dimkit {

bool LineOfSight(const Camera& cam, double u, double v, double value, Eigen::Vector3d* point,
                 Eigen::Vector3d* direction) {
  const double step = std::max(1.0, std::fabs(value) * 0.01);
  *point = cam.Unproject(u, v, value);
  const Eigen::Vector3d b = cam.Unproject(u, v, value + step);
  *direction = b - *point;
  if (!point->allFinite() || !direction->allFinite() || direction->norm() == 0) return false;
  direction->normalize();
  return true;
}

std::optional<double> BaseToHeight(const Camera& ref, const Camera& query, double u, double v, double value) {
  Eigen::Vector3d o, dr, p, oq, dq;
  if (!LineOfSight(ref, u, v, value, &o, &dr) || !query.Project(o, &p) ||
      !LineOfSight(query, p[0], p[1], p[2], &oq, &dq))
    return std::nullopt;
  const double angle = std::acos(std::clamp(std::fabs(dr.dot(dq)), 0.0, 1.0));
  return 2 * std::tan(angle / 2);
}

std::string ViewRejection(double overlap, double bh, double min_overlap, double min_bh, double max_bh) {
  if (overlap < min_overlap) return StrCat("overlap ", overlap, " < ", min_overlap);
  if (bh < min_bh || bh > max_bh) return StrCat("B/H ", bh, " outside [", min_bh, ", ", max_bh, "]");
  return "";
}

double ViewScore(double overlap, double bh) { return overlap / (1 + std::fabs(bh - 0.3)); }

}  // namespace dimkit
