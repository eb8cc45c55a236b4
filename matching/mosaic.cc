#include "matching/mosaic.h"

#include <algorithm>

#include "core/error.h"

namespace dimkit::matching {

Mosaic JoinTiles(const std::vector<MosaicTile>& tiles, int width, int height, const MosaicOptions& options) {
  Mosaic m;
  m.value = RasterF(width, height, kInvalidDepth);
  Raster<uint8_t> hits(width, height, 0);
  auto inside = [](const TileWindow& t, int x, int y) { return x >= t.x0 && y >= t.y0 && x < t.x0 + t.w && y < t.y0 + t.h; };
  for (const MosaicTile& t : tiles) {
    DIMKIT_CHECK(t.value && t.value->Width() == t.window.rw && t.value->Height() == t.window.rh);
    DIMKIT_CHECK(t.window.rx0 >= 0 && t.window.ry0 >= 0 && t.window.rx0 + t.window.rw <= width &&
                 t.window.ry0 + t.window.rh <= height);
  }
  if (options.blend == Blend::kCore) {
    for (const MosaicTile& t : tiles) {
      const TileWindow& w = t.window;
      for (int y = w.y0; y < w.y0 + w.h; ++y)
        for (int x = w.x0; x < w.x0 + w.w; ++x) {
          m.value.At(x, y) = t.value->At(x - w.rx0, y - w.ry0);
          m.overlaps += hits.At(x, y) == 1;
          hits.At(x, y) = 1;
        }
    }
  } else {
    // Weights fall linearly to zero over the margin towards region edges inside the image (at
    // the image's own edges there is no neighbour to blend with).
    RasterF sum(width, height, 0.0f), wsum(width, height, 0.0f);
    for (const MosaicTile& t : tiles) {
      const TileWindow& r = t.window;
      const double ramp = std::max(1, t.margin);
      for (int y = r.ry0; y < r.ry0 + r.rh; ++y)
        for (int x = r.rx0; x < r.rx0 + r.rw; ++x) {
          if (inside(r, x, y)) hits.At(x, y) = 1;
          const float v = t.value->At(x - r.rx0, y - r.ry0);
          if (!IsValid(v)) continue;
          double w = 1;
          if (r.rx0 > 0) w = std::min(w, (x - r.rx0 + 0.5) / ramp);
          if (r.ry0 > 0) w = std::min(w, (y - r.ry0 + 0.5) / ramp);
          if (r.rx0 + r.rw < width) w = std::min(w, (r.rx0 + r.rw - x - 0.5) / ramp);
          if (r.ry0 + r.rh < height) w = std::min(w, (r.ry0 + r.rh - y - 0.5) / ramp);
          sum.At(x, y) += float(w * v);
          wsum.At(x, y) += float(w);
        }
    }
    for (size_t i = 0; i < m.value.Size(); ++i)
      if (wsum.Data()[i] > 0) m.value.Data()[i] = sum.Data()[i] / wsum.Data()[i];
  }
  for (uint8_t h : hits.Vector()) m.owned += h;
  return m;
}

}  // namespace dimkit::matching
