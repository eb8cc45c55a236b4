#include "matching/cost_volume.h"

#include <algorithm>

#include "core/error.h"
#include "core/memory.h"

namespace dimkit::matching {

Envelope Envelope::Full(int width, int height, int depth) {
  Envelope e;
  e.width = width;
  e.height = height;
  e.depth = depth;
  e.begin = Raster<int32_t>(width, height, 0);
  e.count = Raster<int32_t>(width, height, depth);
  return e;
}

int64_t Envelope::Cells() const {
  int64_t n = 0;
  for (int32_t c : count.Vector()) n += c;
  return n;
}

int Envelope::MaxCount() const {
  int m = 0;
  for (int32_t c : count.Vector()) m = std::max(m, static_cast<int>(c));
  return m;
}

CostVolume::CostVolume(Envelope envelope, uint16_t fill) : env_(std::move(envelope)) {
  DIMKIT_CHECK(env_.begin.Width() == env_.width && env_.count.Height() == env_.height);
  const size_t n = static_cast<size_t>(env_.width) * env_.height;
  offset_.resize(n + 1);
  int64_t o = 0;
  for (size_t i = 0; i < n; ++i) {
    const int b = env_.begin.Data()[i], c = env_.count.Data()[i];
    DIMKIT_CHECK_MSG(c >= 1 && b >= 0 && b + c <= env_.depth, "envelope [", b, ", ", b + c,
                     ") outside [0, ", env_.depth, ")");
    offset_[i] = o;
    o += c;
  }
  offset_[n] = o;
  ResizeHuge(&cells_, static_cast<size_t>(o), fill);
}

int64_t CostVolume::Bytes() const {
  return static_cast<int64_t>(cells_.size() * sizeof(uint16_t) + offset_.size() * sizeof(int64_t));
}

}  // namespace dimkit::matching
