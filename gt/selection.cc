#include "gt/selection.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/counting_sort.h"
#include "core/memory.h"

namespace dimkit::gt {

namespace {

// Whether the point in extended pixel (u, v), at range `mine`, lies behind the front surface:
// some point in the window is nearer by more than the tolerance plus what a surface tilted up
// to max_incidence explains over their distance. `range_at(x, y)` is +inf for empty pixels;
// the first nearest in scan order decides, as in the reference.
template <class RangeAt>
bool BehindFront(int u, int v, float mine, int w, int h, int r, double slope, double pixel_angle,
                 double tolerance, RangeAt range_at) {
  float nearest = mine;
  int du_best = 0, dv_best = 0;
  for (int dv = -r; dv <= r; ++dv) {
    const int y = v + dv;
    if (y < 0 || y >= h) continue;
    for (int du = -r; du <= r; ++du) {
      const int x = u + du;
      if (x < 0 || x >= w) continue;
      const float other = range_at(x, y);
      if (other < nearest) { nearest = other; du_best = du; dv_best = dv; }
    }
  }
  const double px = std::sqrt(double(du_best * du_best + dv_best * dv_best));
  return mine - nearest > tolerance + slope * mine * pixel_angle * px;
}

}  // namespace

SparseDepth SelectClosest(const ProjectedPoints& p, const std::vector<uint8_t>& keep, int w, int h,
                          double pixel_angle, const SelectionOptions& o, int margin) {
  o.Check();
  DIMKIT_CHECK(margin >= 0);
  const int img_w = w, img_h = h;
  w += 2 * margin;
  h += 2 * margin;
  // `value` holds each pixel's best range until the front-surface decisions are made, then the
  // selected point's value: no second full-size raster.
  SparseDepth s{DepthMap(w, h, std::numeric_limits<float>::infinity()), Raster<int32_t>(w, h, -1), margin};
  const size_t n = p.Size();
  // Points are bucketed by bands of image rows (a stable counting sort, so each band sees its
  // points in index order), then the bands are filled in parallel: the same nearest point per
  // pixel as one serial pass, ties going to the lower index.
  constexpr int kBandRows = 64;
  const int bands = (h + kBandRows - 1) / kBandRows;
  auto pixel_of = [&](size_t i, int* u, int* v) {
    *u = static_cast<int>(std::lround(p.u[i])) + margin;
    *v = static_cast<int>(std::lround(p.v[i])) + margin;
    return keep[i] && *u >= 0 && *v >= 0 && *u < w && *v < h;
  };
  std::vector<uint32_t> by_band;
  std::vector<size_t> band_start;
  StableCountingSort(n, static_cast<uint32_t>(bands), [&](size_t i) {
    int u, v;
    return pixel_of(i, &u, &v) ? static_cast<uint32_t>(v / kBandRows) : static_cast<uint32_t>(bands);
  }, &by_band, &band_start);
  auto band_rows = [&](int b, int* v0, int* v1) {
    *v0 = b * kBandRows;
    *v1 = std::min(h, *v0 + kBandRows);
  };
  std::atomic<uint64_t> candidates{0};
  tbb::parallel_for(0, bands, [&](int b) {
    uint64_t inside = 0;
    for (size_t t = band_start[b]; t < band_start[b + 1]; ++t) {
      const uint32_t i = by_band[t];
      int u, v;
      pixel_of(i, &u, &v);
      inside += u >= margin && u < margin + img_w && v >= margin && v < margin + img_h;
      int32_t& best = s.index.At(u, v);
      float& best_range = s.value.At(u, v);
      if (best < 0 || p.range[i] < best_range) {
        best = static_cast<int32_t>(i);
        best_range = p.range[i];
      }
    }
    candidates += inside;
  });
  s.candidates = candidates;

  // Front-surface test, decided for every pixel on the ranges before any drop, then applied.
  const int r = o.window_radius_px;
  const double slope = std::tan(o.max_incidence_deg * M_PI / 180.0);
  std::vector<std::vector<int64_t>> dropped(bands);  // per band, in pixel order
  tbb::parallel_for(0, bands, [&](int b) {
    int v0, v1;
    band_rows(b, &v0, &v1);
    for (int v = v0; v < v1; ++v)
      for (int u = 0; u < w; ++u) {
        if (s.index.At(u, v) < 0) continue;
        if (BehindFront(u, v, s.value.At(u, v), w, h, r, slope, pixel_angle, o.front_tolerance_m,
                        [&](int x, int y) { return s.value.At(x, y); }))
          dropped[b].push_back(static_cast<int64_t>(v) * w + u);
      }
  });
  std::atomic<uint64_t> selected{0}, behind{0};
  tbb::parallel_for(0, bands, [&](int b) {
    int v0, v1;
    band_rows(b, &v0, &v1);
    uint64_t my_selected = 0, my_behind = 0;
    size_t next = 0;
    for (int v = v0; v < v1; ++v)
      for (int u = 0; u < w; ++u) {
        const int64_t pix = static_cast<int64_t>(v) * w + u;
        int32_t& idx = s.index.Data()[pix];
        float& val = s.value.Data()[pix];
        if (idx < 0) { val = kInvalidDepth; continue; }
        const bool in_image = u >= margin && u < margin + img_w && v >= margin && v < margin + img_h;
        if (next < dropped[b].size() && dropped[b][next] == pix) {
          ++next;
          idx = -1;
          val = kInvalidDepth;
          my_behind += in_image;
          continue;
        }
        val = p.value[idx];
        my_selected += in_image;
      }
    selected += my_selected;
    behind += my_behind;
  });
  s.selected = selected;
  s.behind_front = behind;
  return s;
}

SparseDepth SelectClosestReference(const ProjectedPoints& p, const std::vector<uint8_t>& keep, int w, int h,
                                   double pixel_angle, const SelectionOptions& o, int margin) {
  o.Check();
  const int img_w = w, img_h = h;
  w += 2 * margin;
  h += 2 * margin;
  SparseDepth s{DepthMap(w, h, kInvalidDepth), Raster<int32_t>(w, h, -1), margin};
  auto in_image = [&](int u, int v) { return u >= margin && u < margin + img_w && v >= margin && v < margin + img_h; };
  for (size_t i = 0; i < p.Size(); ++i) {
    const int u = static_cast<int>(std::lround(p.u[i])) + margin, v = static_cast<int>(std::lround(p.v[i])) + margin;
    if (!keep[i] || !s.index.Contains(u, v)) continue;
    s.candidates += in_image(u, v);
    int32_t& best = s.index.At(u, v);
    if (best < 0 || p.range[i] < p.range[best]) best = static_cast<int32_t>(i);
  }
  auto range_at = [&](int x, int y) {
    const int32_t i = s.index.At(x, y);
    return i < 0 ? std::numeric_limits<float>::infinity() : p.range[i];
  };
  const double slope = std::tan(o.max_incidence_deg * M_PI / 180.0);
  Raster<uint8_t> drop(w, h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (s.index.At(u, v) >= 0)
        drop.At(u, v) = BehindFront(u, v, range_at(u, v), w, h, o.window_radius_px, slope, pixel_angle,
                                    o.front_tolerance_m, range_at);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      int32_t& idx = s.index.At(u, v);
      if (idx < 0) continue;
      if (drop.At(u, v)) {
        idx = -1;
        s.behind_front += in_image(u, v);
      } else {
        s.value.At(u, v) = p.value[idx];
        s.selected += in_image(u, v);
      }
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
