// The cost volume on a per-pixel range of hypotheses (the envelope), MicMac-style: pixel p holds
// the hypotheses [begin(p), begin(p) + count(p)) and their costs lie contiguously at offset(p).
// A full W x H x D cube is the special case begin = 0, count = D; finer pyramid levels hold only
// the envelope their coarser level allows, which is what keeps a 4000 x 3000 reference in memory.
//
// Costs are quantised to uint16: cost 1.0 = kCostScale. Every stage downstream (SGM sums of 16
// paths included) stays within uint16 because costs are <= kCostScale and P2 <= 2 kCostScale.
#pragma once

#include <cstdint>
#include <vector>

#include "core/raster.h"

namespace dimkit::matching {

constexpr int kCostScale = 1024;

inline uint16_t QuantiseCost(float cost) {
  const float c = cost < 0 ? 0.f : (cost > 1 ? 1.f : cost);
  return static_cast<uint16_t>(c * kCostScale + 0.5f);
}

// Per-pixel hypothesis ranges, the shape of a CostVolume.
struct Envelope {
  int width = 0, height = 0, depth = 0;  // depth = number of hypotheses of the level
  Raster<int32_t> begin;                 // first hypothesis index per pixel
  Raster<int32_t> count;                 // number of hypotheses per pixel (>= 1)

  static Envelope Full(int width, int height, int depth);
  // Cells over all pixels.
  int64_t Cells() const;
  // Largest per-pixel range (for buffer sizes).
  int MaxCount() const;
};

class CostVolume {
 public:
  CostVolume() = default;
  explicit CostVolume(Envelope envelope, uint16_t fill = kCostScale);

  int Width() const { return env_.width; }
  int Height() const { return env_.height; }
  int Depth() const { return env_.depth; }
  const Envelope& Shape() const { return env_; }
  int Begin(int x, int y) const { return env_.begin.At(x, y); }
  int Count(int x, int y) const { return env_.count.At(x, y); }
  int64_t Offset(int x, int y) const { return offset_[static_cast<size_t>(y) * env_.width + x]; }
  int64_t RowOffset(int y) const { return offset_[static_cast<size_t>(y) * env_.width]; }
  int64_t Cells() const { return static_cast<int64_t>(cells_.size()); }

  uint16_t* Cell(int x, int y) { return cells_.data() + Offset(x, y); }
  const uint16_t* Cell(int x, int y) const { return cells_.data() + Offset(x, y); }
  uint16_t* Data() { return cells_.data(); }
  const uint16_t* Data() const { return cells_.data(); }
  // Cost of hypothesis d at (x, y), or `outside` when d is not in the pixel's range.
  uint16_t At(int x, int y, int d, uint16_t outside) const {
    const int b = Begin(x, y);
    return d >= b && d < b + Count(x, y) ? Cell(x, y)[d - b] : outside;
  }
  // Bytes held (cells and offsets).
  int64_t Bytes() const;

 private:
  Envelope env_;
  std::vector<int64_t> offset_;  // width * height + 1
  std::vector<uint16_t> cells_;
};

}  // namespace dimkit::matching
