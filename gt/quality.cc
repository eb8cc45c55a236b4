#include "gt/quality.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"
#include "gt/densify.h"
#include "gt/selection.h"

namespace dimkit::gt {
using nlohmann::json;

namespace {

DenseFigures Dense(const DepthMap& gt, const DepthMap& truth, const Mask& seen) {
  DenseFigures f;
  std::vector<float> e;
  int64_t seen_n = 0, seen_valid = 0, valid = 0, over = 0;
  for (size_t i = 0; i < gt.Size(); ++i) {
    const float g = gt.Data()[i], t = truth.Data()[i];
    const bool s = seen.Data()[i] != 0;
    if (IsValid(g) && IsValid(t)) {
      ++valid;
      over += std::abs(g - t) > 0.5;
      if (s) e.push_back(g - t);
    }
    if (s && IsValid(t)) {
      ++seen_n;
      seen_valid += IsValid(g);
    }
  }
  f.valid = valid;
  f.over_half_m_pct = valid ? 100.0 * over / valid : 0;
  f.coverage_pct = seen_n ? 100.0 * seen_valid / seen_n : 0;
  if (!e.empty()) f.nmad_m = Nmad(std::move(e));
  return f;
}

}  // namespace

GtQuality EvaluateGtAgainstTruth(const ImageGt& g, const Camera& camera, const ImageTruth& truth,
                                 const GtOptions& o) {
  GtQuality q;
  const Camera* true_cam = truth.camera;
  const DepthMap& depth = *truth.depth;
  const Mask& seen = *truth.lidar_seen;
  DIMKIT_CHECK(SameSize(depth, seen) && depth.Width() == camera.Width() && depth.Height() == camera.Height());
  if (const auto* p = dynamic_cast<const PinholeCamera*>(true_cam)) {
    // Nadir = looking within 10 degrees of straight down.
    q.oblique = p->ViewDirection().z() > -std::cos(10 * M_PI / 180);
  }
  q.rpc = true_cam->ValueIsHeight();
  // Classify each projected point through the true camera.
  const size_t n = g.points.Size();
  std::vector<int8_t> kind(n, 0);  // 1 hidden, 2 visible, 0 ambiguous / outside
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d uvd;
    if (!true_cam->Project({g.points.xyz[3 * i], g.points.xyz[3 * i + 1], g.points.xyz[3 * i + 2]}, &uvd)) continue;
    const int u0 = static_cast<int>(std::floor(uvd.x())), v0 = static_cast<int>(std::floor(uvd.y()));
    float tmin = 1e30f, tmax = -1e30f;
    bool near = false, any = false;
    for (int dv = 0; dv <= 1; ++dv)
      for (int du = 0; du <= 1; ++du) {
        if (!depth.Contains(u0 + du, v0 + dv)) continue;
        const float z = depth.At(u0 + du, v0 + dv);
        if (!IsValid(z)) continue;
        any = true;
        tmin = std::min(tmin, z);
        tmax = std::max(tmax, z);
        near |= std::abs(uvd.z() - z) <= 0.1;
      }
    if (!any) continue;
    // Behind the surface: farther in depth, or lower in height (RPC images).
    const bool behind = camera.ValueIsHeight() ? uvd.z() < tmin - 0.2 : uvd.z() > tmax + 0.2;
    if (behind) kind[i] = 1;
    else if (near) kind[i] = 2;
  }
  for (size_t i = 0; i < n; ++i) {
    if (kind[i] == 1) { ++q.hidden; q.hidden_removed += !g.visibility.keep[i]; }
    if (kind[i] == 2) { ++q.visible; q.visible_kept += g.visibility.keep[i]; }
  }
  for (int v = 0; v < g.sparse.ImageHeight(); ++v)
    for (int u = 0; u < g.sparse.ImageWidth(); ++u)
      if (const int32_t i = g.sparse.IndexAt(u, v); i >= 0) { ++q.sparse_selected; q.sparse_hidden += kind[i] == 1; }
  q.dense = Dense(g.dense.value, depth, seen);
  // The naive peer: nearest point per pixel, no visibility filter, no front-surface test.
  const std::vector<uint8_t> all(n, 1);
  SelectionOptions zo = o.selection;
  zo.window_radius_px = 0;
  // Same margin as the GT, so both are densified up to the image border.
  const SparseDepth zb = SelectClosest(g.points, all, camera.Width(), camera.Height(), g.pixel_angle, zo,
                                               g.sparse.margin);
  for (int v = 0; v < zb.ImageHeight(); ++v)
    for (int u = 0; u < zb.ImageWidth(); ++u)
      if (const int32_t i = zb.IndexAt(u, v); i >= 0) { ++q.zbuffer_selected; q.zbuffer_hidden += kind[i] == 1; }
  q.zbuffer_dense = Dense(Densify(g.points, zb, g.pixel_angle, camera.ValueIsHeight(), o.densify).value, depth, seen);
  return q;
}

json GtQuality::ToJson() const {
  auto dense_json = [](const DenseFigures& d) {
    return json{{"nmad_m", d.nmad_m}, {"over_0.5m_pct", d.over_half_m_pct},
                {"coverage_of_lidar_seen_pct", d.coverage_pct}, {"valid_pixels", d.valid}};
  };
  return {{"view", View()},
          {"hidden_points", hidden}, {"hidden_removed_pct", HiddenRemovedPct()},
          {"visible_points", visible}, {"visible_kept_pct", VisibleKeptPct()},
          {"sparse_hidden_pct", sparse_selected ? 100.0 * sparse_hidden / sparse_selected : 0},
          {"zbuffer_sparse_hidden_pct", zbuffer_selected ? 100.0 * zbuffer_hidden / zbuffer_selected : 0},
          {"dense", dense_json(dense)}, {"zbuffer_dense", dense_json(zbuffer_dense)}};
}

json QualityReportJson(const std::vector<std::pair<std::string, GtQuality>>& q) {
  json j = json::object();
  for (const auto& [id, g] : q) j[id] = g.ToJson();
  return j;
}

std::string QualityReportMarkdown(const std::vector<std::pair<std::string, GtQuality>>& q) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << "| image | view | hidden removed % | visible kept % | hidden in sparse % | z-buffer: hidden in sparse % "
       "| NMAD cm | >0.5 m % | coverage % | z-buffer NMAD cm | z-buffer >0.5 m % | z-buffer coverage % |\n"
       "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& [id, g] : q) {
    const double sh = g.sparse_selected ? 100.0 * g.sparse_hidden / g.sparse_selected : 0;
    const double zh = g.zbuffer_selected ? 100.0 * g.zbuffer_hidden / g.zbuffer_selected : 0;
    s << "| " << id << " | " << g.View() << " | " << g.HiddenRemovedPct()
      << " | " << g.VisibleKeptPct() << " | " << sh << " | " << zh << " | " << 100 * g.dense.nmad_m
      << " | " << g.dense.over_half_m_pct << " | " << g.dense.coverage_pct << " | "
      << 100 * g.zbuffer_dense.nmad_m << " | " << g.zbuffer_dense.over_half_m_pct << " | "
      << g.zbuffer_dense.coverage_pct << " |\n";
  }
  s << "\nHidden: the point lies > 0.2 m behind the true surface; visible: within 0.1 m (through the "
       "true camera). NMAD over pixels whose surface the Lidar saw; >0.5 m over all valid GT pixels; "
       "coverage = share of Lidar-seen pixels with a GT value.\n";
  return s.str();
}

}  // namespace dimkit::gt
