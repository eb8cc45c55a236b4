#include "gt/tile_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dimkit::gt {
namespace {

bool Unknown(const Box3& b) { return !(b[0] <= b[3] && b[1] <= b[4] && b[2] <= b[5]); }

}  // namespace

bool BoxMeetsImage(const Camera& camera, const Box3& box, double margin_px) {
  if (Unknown(box)) return true;
  double vmin, vmax;
  if (camera.ValueIsHeight()) {
    vmin = box[2];
    vmax = box[5];
  } else {
    // Depths of the corners: a projection's third value is z_cam for a pinhole, NaN behind.
    const auto* pinhole = dynamic_cast<const PinholeCamera*>(&camera);
    vmin = std::numeric_limits<double>::infinity();
    vmax = -vmin;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d x(box[(c & 1) ? 3 : 0], box[(c & 2) ? 4 : 1], box[(c & 4) ? 5 : 2]);
      const double z = pinhole ? (pinhole->rotation() * (x - pinhole->center())).z() : 0;
      vmin = std::min(vmin, z);
      vmax = std::max(vmax, z);
    }
    if (vmax <= 0) return false;     // the whole box is behind the camera
    vmin = std::max(vmin, 1e-3);     // the part in front
  }
  // World bounds of the viewing volume between vmin and vmax.
  double lo[3] = {std::numeric_limits<double>::infinity(), lo[0], lo[0]};
  double hi[3] = {-lo[0], -lo[0], -lo[0]};
  const double w = camera.Width(), h = camera.Height(), m = margin_px;
  auto add = [&](double u, double v) {
    for (double value : {vmin, vmax}) {
      const Eigen::Vector3d x = camera.Unproject(u, v, value);
      for (int k = 0; k < 3; ++k)
        if (std::isfinite(x[k])) lo[k] = std::min(lo[k], x[k]), hi[k] = std::max(hi[k], x[k]);
    }
  };
  constexpr int kSamples = 16;
  for (int i = 0; i <= kSamples; ++i) {
    const double t = double(i) / kSamples;
    const double u = -0.5 - m + t * (w + 2 * m), v = -0.5 - m + t * (h + 2 * m);
    add(u, -0.5 - m);
    add(u, h - 0.5 + m);
    add(-0.5 - m, v);
    add(w - 0.5 + m, v);
  }
  if (!(lo[0] <= hi[0])) return true;  // nothing unprojected: cannot tell, keep the tile
  for (int k = 0; k < 3; ++k)
    if (box[k] > hi[k] || box[3 + k] < lo[k]) return false;
  return true;
}

TileChoice ChooseTiles(const Camera& camera, const std::vector<Box3>& tiles, double margin_px) {
  TileChoice c;
  for (size_t i = 0; i < tiles.size(); ++i)
    (BoxMeetsImage(camera, tiles[i], margin_px) ? c.used : c.skipped).push_back(int(i));
  return c;
}

}  // namespace dimkit::gt
