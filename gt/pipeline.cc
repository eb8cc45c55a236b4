#include "gt/pipeline.h"

#include <chrono>
#include <cmath>

namespace dimkit::gt {
namespace {
double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

double PixelAngle(const Camera& cam) {
  if (const auto* p = dynamic_cast<const PinholeCamera*>(&cam)) return 1.0 / p->fx();
  // RPC: ground footprint of one pixel at the centre over the distance to the 20 km reference
  // used by the range of reproject.cc.
  const double u = (cam.Width() - 1) / 2.0, v = (cam.Height() - 1) / 2.0;
  const Eigen::Vector3d a = cam.Unproject(u, v, 0), b = cam.Unproject(u + 1, v, 0);
  return (a - b).norm() / 20000.0;
}

ImageGt ComputeImageGt(PointStream* lidar, const Camera& cam, const GtOptions& o, bool keep_xyz) {
  o.Check();
  ImageGt g;
  auto t = std::chrono::steady_clock::now();
  g.points = Reproject(lidar, cam, o.reproject, &g.reproject, keep_xyz);
  const double t_reproject = Since(t);
  g.pixel_angle = PixelAngle(cam);
  t = std::chrono::steady_clock::now();
  g.visibility = FilterVisibility(g.points, o.visibility);
  const int margin = static_cast<int>(std::floor(o.reproject.margin_px));
  if (o.visibility.guards && o.visibility.walls) {
    g.walls = RemoveBehindWalls(g.points, cam, cam.Width(), cam.Height(), margin, o.visibility, &g.visibility.keep);
    g.visibility.kept -= g.walls.removed;
    g.visibility.removed += g.walls.removed;
  }
  const double t_visibility = Since(t);
  t = std::chrono::steady_clock::now();
  // The selection extends over the reprojection margin: triangles then reach the image border.
  g.sparse = SelectClosest(g.points, g.visibility.keep, cam.Width(), cam.Height(), g.pixel_angle, o.selection, margin);
  const double t_select = Since(t);
  t = std::chrono::steady_clock::now();
  g.dense = Densify(g.points, g.sparse, g.pixel_angle, cam.ValueIsHeight(), o.densify);
  const double t_densify = Since(t);
  if (g.points.Size() == 0) g.warnings.push_back("no Lidar point reaches this image: its GT is empty");

  nlohmann::json passes = nlohmann::json::array();
  for (const auto& p : g.visibility.passes)
    passes.push_back({{"evaluated", p.evaluated}, {"searched", p.searched}, {"removed", p.removed}, {"seconds", p.seconds}});
  g.stats = {
      {"value", cam.ValueIsHeight() ? "height" : "depth"},
      {"reproject", {{"read", g.reproject.read}, {"dropped_class", g.reproject.dropped_class},
                     {"outside_or_behind", g.reproject.behind_or_outside},
                     {"outliers", g.reproject.outliers}, {"projected", g.reproject.projected},
                     {"seconds", t_reproject}}},
      {"visibility", {{"kept", g.visibility.kept}, {"removed_as_hidden", g.visibility.removed},
                      {"passes", passes},
                      {"walls", {{"edge_points", g.walls.edge_points}, {"removed", g.walls.removed},
                                 {"seconds", g.walls.seconds}}},
                      {"seconds", t_visibility}}},
      {"selection", {{"candidates", g.sparse.candidates}, {"selected", g.sparse.selected},
                     {"behind_front_surface", g.sparse.behind_front}, {"seconds", t_select}}},
      {"densify", {{"triangles", g.dense.triangles}, {"kept", g.dense.kept_triangles},
                   {"rejected_long", g.dense.rejected_long}, {"rejected_jump", g.dense.rejected_jump},
                   {"rejected_sliver", g.dense.rejected_sliver}, {"max_edge_px", g.dense.max_edge_px},
                   {"lidar_pixels", g.dense.lidar_pixels},
                   {"interpolated_pixels", g.dense.interpolated_pixels}, {"seconds", t_densify}}},
      // The counts cli.md names: projected, kept, removed as hidden.
      {"projected", g.reproject.projected}, {"kept", g.visibility.kept},
      {"removed_as_hidden", g.visibility.removed},
      {"warnings", g.warnings},
      {"parameters", o.ToJson()}};
  return g;
}

}  // namespace dimkit::gt
