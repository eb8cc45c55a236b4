// Raster<T>: a row-major width x height grid of one band.
//
// Pixel convention (formats.md): column u to the right, row v down, the centre of the top-left
// pixel is (0, 0); At(u, v) addresses the pixel whose centre is (u, v).
// Float rasters use NaN as the only invalid value in memory; io/ converts a file's declared
// nodata to NaN on read. Integer rasters have no invalid value of their own (masks use 0).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/memory.h"

namespace dimkit {

// Optional georeferencing of a raster: GDAL's affine geotransform (to the *corner* of the
// top-left pixel, as GDAL stores it) and the CRS as WKT. Absent for image-geometry rasters.
struct GeoReference {
  std::array<double, 6> transform{0, 1, 0, 0, 0, 1};
  std::string crs_wkt;  // may be empty when the file has a transform but no CRS
  // The georeferencing of a window whose top-left pixel is (dx, dy) of this raster.
  GeoReference Shifted(double dx, double dy) const {
    GeoReference g = *this;
    g.transform[0] += dx * transform[1] + dy * transform[2];
    g.transform[3] += dx * transform[4] + dy * transform[5];
    return g;
  }
};

template <typename T>
class Raster {
 public:
  using value_type = T;

  Raster() = default;
  Raster(int width, int height, T fill = T{}) : width_(width), height_(height) {
    const size_t n = CheckedSize(width, height);
    ResizeHuge(&data_, n, fill);  // advised pages, faulted in in parallel
  }

  int Width() const { return width_; }
  int Height() const { return height_; }
  size_t Size() const { return data_.size(); }
  bool Empty() const { return data_.empty(); }

  T& At(int u, int v) { return data_[Index(u, v)]; }
  const T& At(int u, int v) const { return data_[Index(u, v)]; }
  T* Row(int v) { return data_.data() + static_cast<size_t>(v) * width_; }
  const T* Row(int v) const { return data_.data() + static_cast<size_t>(v) * width_; }
  T* Data() { return data_.data(); }
  const T* Data() const { return data_.data(); }
  std::vector<T>& Vector() { return data_; }
  const std::vector<T>& Vector() const { return data_; }

  bool Contains(int u, int v) const { return u >= 0 && v >= 0 && u < width_ && v < height_; }
  void Fill(T value) { std::fill(data_.begin(), data_.end(), value); }

  const std::optional<GeoReference>& Geo() const { return geo_; }
  void SetGeo(std::optional<GeoReference> geo) { geo_ = std::move(geo); }

 private:
  static size_t CheckedSize(int width, int height) {
    DIMKIT_CHECK_MSG(width >= 0 && height >= 0, "raster size ", width, "x", height);
    return static_cast<size_t>(width) * static_cast<size_t>(height);
  }
  size_t Index(int u, int v) const {
    return static_cast<size_t>(v) * static_cast<size_t>(width_) + static_cast<size_t>(u);
  }

  int width_ = 0;
  int height_ = 0;
  std::vector<T> data_;
  std::optional<GeoReference> geo_;
};

// Minimum over the (2 r + 1)^2 window around each pixel, windows clipped at the border
// (separable: rows, then columns).
template <typename T>
Raster<T> MinFilter(const Raster<T>& in, int r) {
  const int w = in.Width(), h = in.Height();
  Raster<T> rows(w, h), out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      T m = in.At(x, y);
      for (int d = std::max(0, x - r); d <= std::min(w - 1, x + r); ++d) m = std::min(m, in.At(d, y));
      rows.At(x, y) = m;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      T m = rows.At(x, y);
      for (int d = std::max(0, y - r); d <= std::min(h - 1, y + r); ++d) m = std::min(m, rows.At(x, d));
      out.At(x, y) = m;
    }
  return out;
}

// Depth (metres along the optical axis) or height (metres) per pixel; NaN = no value.
using DepthMap = Raster<float>;
using RasterF = Raster<float>;
using Image8 = Raster<uint8_t>;
using Image16 = Raster<uint16_t>;
using Mask = Raster<uint8_t>;  // 0 = ignore, non-zero = use

constexpr float kInvalidDepth = std::numeric_limits<float>::quiet_NaN();
inline bool IsValid(float value) { return std::isfinite(value); }

template <typename A, typename B>
bool SameSize(const Raster<A>& a, const Raster<B>& b) {
  return a.Width() == b.Width() && a.Height() == b.Height();
}

}  // namespace dimkit
