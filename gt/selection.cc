#include "gt/selection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/memory.h"

namespace dimkit::gt {

SparseDepth SelectClosest(const ProjectedPoints& p, const std::vector<uint8_t>& keep, int w, int h,
                          double pixel_angle, const SelectionOptions& o, int margin) {
  o.Check();
  DIMKIT_CHECK(margin >= 0);
  const int img_w = w, img_h = h;
  w += 2 * margin;
  h += 2 * margin;
  SparseDepth s{DepthMap(w, h, kInvalidDepth), Raster<int32_t>(w, h, -1), margin};
  const size_t n = p.Size();
  // Points are bucketed by bands of image rows (a stable counting sort, so each band sees its
  // points in index order), then the bands are filled in parallel: the same nearest point per
  // pixel as one serial pass, ties going to the lower index.
  constexpr int kBandRows = 64;
  const int bands = (h + kBandRows - 1) / kBandRows;
  std::vector<int32_t> pixel_row;  // per point: its image row, -1 = dropped or outside
  ResizeHuge(&pixel_row, n);
  std::vector<size_t> band_start(bands + 1, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const int u = static_cast<int>(std::lround(p.u[i])) + margin, v = static_cast<int>(std::lround(p.v[i])) + margin;
      pixel_row[i] = keep[i] && s.value.Contains(u, v) ? v : -1;
    }
  });
  for (size_t i = 0; i < n; ++i)
    if (pixel_row[i] >= 0) ++band_start[pixel_row[i] / kBandRows + 1];
  for (int b = 0; b < bands; ++b) band_start[b + 1] += band_start[b];
  std::vector<uint32_t> by_band;
  ResizeHuge(&by_band, band_start[bands]);
  {
    std::vector<size_t> fill(band_start.begin(), band_start.end() - 1);
    for (size_t i = 0; i < n; ++i)
      if (pixel_row[i] >= 0) by_band[fill[pixel_row[i] / kBandRows]++] = static_cast<uint32_t>(i);
  }
  std::vector<std::vector<int64_t>> band_pixels(bands);  // pixels holding a point, per band
  tbb::parallel_for(0, bands, [&](int b) {
    for (size_t t = band_start[b]; t < band_start[b + 1]; ++t) {
      const uint32_t i = by_band[t];
      const int u = static_cast<int>(std::lround(p.u[i])) + margin, v = pixel_row[i];
      int32_t& best = s.index.At(u, v);
      if (best < 0) band_pixels[b].push_back(static_cast<int64_t>(v) * w + u);
      if (best < 0 || p.range[i] < p.range[best]) best = static_cast<int32_t>(i);
    }
  });
  std::vector<int64_t> occupied;
  for (const auto& bp : band_pixels) occupied.insert(occupied.end(), bp.begin(), bp.end());
  band_pixels = {};

  auto range_at = [&](int u, int v) {
    const int32_t i = s.index.At(u, v);
    return i < 0 ? std::numeric_limits<float>::infinity() : p.range[i];
  };
  // Front-surface test: a pixel's point is dropped when a point in the window is nearer by more
  // than the tolerance plus what a surface tilted up to max_incidence could explain. Decisions
  // use the ranges before any drop (all decided first, applied after).
  const int r = o.window_radius_px;
  const double slope = std::tan(o.max_incidence_deg * M_PI / 180.0);
  std::vector<uint8_t> drop(occupied.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, occupied.size(), 4096), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t k = range.begin(); k < range.end(); ++k) {
      const int64_t pix = occupied[k];
      const int u = static_cast<int>(pix % w), v = static_cast<int>(pix / w);
      const float mine = range_at(u, v);
      float nearest = mine;
      int du_best = 0, dv_best = 0;
      for (int dv = -r; dv <= r; ++dv)
        for (int du = -r; du <= r; ++du) {
          const int x = u + du, y = v + dv;
          if (!s.index.Contains(x, y)) continue;
          const float other = range_at(x, y);
          if (other < nearest) { nearest = other; du_best = du; dv_best = dv; }
        }
      const double px = std::sqrt(double(du_best * du_best + dv_best * dv_best));
      const double allowed = o.front_tolerance_m + slope * mine * pixel_angle * px;
      drop[k] = mine - nearest > allowed;
    }
  });
  auto inside = [&](int64_t pix) {
    const int u = static_cast<int>(pix % w) - margin, v = static_cast<int>(pix / w) - margin;
    return u >= 0 && u < img_w && v >= 0 && v < img_h;
  };
  for (size_t k = 0; k < occupied.size(); ++k) {
    const int64_t pix = occupied[k];
    const bool in_image = inside(pix);
    if (drop[k]) {
      s.index.Data()[pix] = -1;
      s.behind_front += in_image;
      continue;
    }
    s.value.Data()[pix] = p.value[s.index.Data()[pix]];
    s.selected += in_image;
  }
  // Candidates: the kept points inside the image.
  for (size_t t = 0; t < by_band.size(); ++t) {
    const uint32_t i = by_band[t];
    const int u = static_cast<int>(std::lround(p.u[i])), v = pixel_row[i] - margin;
    s.candidates += u >= 0 && u < img_w && v >= 0 && v < img_h;
  }
  return s;
}

DepthMap SparseDepth::Cropped() const {
  DepthMap out(ImageWidth(), ImageHeight(), kInvalidDepth);
  for (int v = 0; v < out.Height(); ++v)
    for (int u = 0; u < out.Width(); ++u) out.At(u, v) = value.At(u + margin, v + margin);
  return out;
}

}  // namespace dimkit::gt
