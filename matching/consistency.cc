#include "matching/consistency.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace dimkit::matching {

void ConsistencyOptions::Check() const {
  DIMKIT_REQUIRE(max_reprojection_px > 0, "--consistency-px: expected > 0, got ", max_reprojection_px);
  DIMKIT_REQUIRE(max_relative_value > 0, "--consistency-rel: expected > 0, got ", max_relative_value);
  DIMKIT_REQUIRE(max_height_m > 0, "--consistency-height: expected > 0, got ", max_height_m);
  DIMKIT_REQUIRE(min_agreeing >= 1, "--consistency-min: expected >= 1, got ", min_agreeing);
}

ConsistencyStats FilterByConsistency(DepthMap* value, const Camera& camera,
                                     const std::vector<ConsistencyView>& views,
                                     const ConsistencyOptions& options) {
  options.Check();
  for (const ConsistencyView& v : views)
    DIMKIT_CHECK(v.value->Width() == v.camera->Width() && v.value->Height() == v.camera->Height());
  const int W = value->Width(), H = value->Height();
  const bool height = camera.ValueIsHeight();
  std::vector<int64_t> checked(H, 0), removed(H, 0);
  DepthMap out = *value;
  tbb::parallel_for(0, H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const float z = value->At(x, y);
      if (!IsValid(z)) continue;
      ++checked[y];
      const Eigen::Vector3d X = camera.Unproject(x, y, z);
      int agree = 0;
      for (const ConsistencyView& v : views) {
        Eigen::Vector3d q;
        if (!v.camera->Project(X, &q)) continue;
        const int qx = static_cast<int>(std::lround(q[0])), qy = static_cast<int>(std::lround(q[1]));
        if (!v.value->Contains(qx, qy)) continue;
        const float zq = v.value->At(qx, qy);
        if (!IsValid(zq)) continue;
        Eigen::Vector3d back;
        if (!camera.Project(v.camera->Unproject(q[0], q[1], zq), &back)) continue;
        const double dpx = std::hypot(back[0] - x, back[1] - y);
        const double dz = std::fabs(back[2] - z);
        if (dpx <= options.max_reprojection_px &&
            (height ? dz <= options.max_height_m : dz <= options.max_relative_value * z))
          ++agree;
      }
      if (agree < options.min_agreeing) {
        out.At(x, y) = kInvalidDepth;
        ++removed[y];
      }
    }
  });
  ConsistencyStats s;
  for (int y = 0; y < H; ++y) {
    s.checked += checked[y];
    s.removed += removed[y];
  }
  s.kept = s.checked - s.removed;
  *value = std::move(out);
  return s;
}

}  // namespace dimkit::matching
