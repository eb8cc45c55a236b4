// RasterSource: rows of a single-band raster on demand, as float. It lets eval/ stream rasters
// far larger than memory by row blocks without knowing about files; io/ implements it on GDAL
// (and PFM), MemoryRasterSource serves a Raster already in memory.
#pragma once

#include <algorithm>
#include <cstring>
#include <string>

#include "core/raster.h"

namespace dimkit {

class RasterSource {
 public:
  virtual ~RasterSource() = default;
  virtual int Width() const = 0;
  virtual int Height() const = 0;
  // Fills out[0 .. rows * Width()) with rows [row, row + rows). Invalid = NaN (the file's
  // declared nodata is already converted); palette rasters give their entries' grey levels.
  virtual void ReadRows(int row, int rows, float* out) = 0;
  // Name for messages (a path).
  virtual std::string Name() const = 0;
};

class MemoryRasterSource : public RasterSource {
 public:
  MemoryRasterSource(const RasterF* raster, std::string name)
      : raster_(raster), name_(std::move(name)) {}
  int Width() const override { return raster_->Width(); }
  int Height() const override { return raster_->Height(); }
  void ReadRows(int row, int rows, float* out) override {
    std::memcpy(out, raster_->Row(row), sizeof(float) * static_cast<size_t>(rows) * Width());
  }
  std::string Name() const override { return name_; }

 private:
  const RasterF* raster_;
  std::string name_;
};

// Owns its raster.
class OwnedRasterSource : public MemoryRasterSource {
 public:
  OwnedRasterSource(RasterF raster, std::string name)
      : MemoryRasterSource(&raster_, std::move(name)), raster_(std::move(raster)) {}

 private:
  RasterF raster_;
};

}  // namespace dimkit
