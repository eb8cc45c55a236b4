// The layered compressor of point formats 6-10 (version 3 items, LASzip 3): layers, the cursor
// that cuts a chunk into them, and the interface of the items after POINT14.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/laz/decoder.h"
#include "io/little_endian.h"

namespace dimkit::io::laz {

// ---- The layered compressor of point formats 6-10 (version 3 items, LASzip 3) -----------------
// A chunk holds its first point raw, then its point count, then the byte size of every layer
// of every item, then the layers. Each layer is an arithmetic-coded stream of its own (x and y
// with the return bits, z, classification, flags, intensity, ...), so that a reader can skip
// what it does not need; a layer of zero bytes means the field never changes in the chunk. The
// predictors keep one context per scanner channel (up to four), switched by the point item.

// Context of return r of n (16 returns) over 6 values and the penetration level min(|n-r|, 7),
// as LASzip tabulates them (also for the r = 0 or n = 0 combinations some files hold).
constexpr uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5}, {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3}, {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};
inline uint32_t ReturnLevel8(uint32_t n, uint32_t r) { return std::min<uint32_t>(n > r ? n - r : r - n, 7); }

// One layer: its bytes and, when it has any, a decoder over them.
struct Layer {
  const uint8_t* data = nullptr;
  uint32_t size = 0;
  std::unique_ptr<Decoder> d;
  bool Changed() const { return d != nullptr; }
};

// Cuts a chunk's bytes into layers, in the order the sizes were listed.
class LayerCursor {
 public:
  LayerCursor(const uint8_t* data, size_t size, const std::string* name) : p_(data), end_(data + size), name_(name) {}
  uint32_t Size() {
    DIMKIT_REQUIRE(end_ - p_ >= 4, *name_, ": LAZ chunk ends inside its layer sizes (truncated or corrupt)");
    const uint32_t v = GetLe<uint32_t>(p_);
    p_ += 4;
    return v;
  }
  void Take(Layer* l, bool open) {
    DIMKIT_REQUIRE(uint64_t(end_ - p_) >= l->size, *name_, ": LAZ layer of ", l->size, " bytes runs past the chunk (",
                   end_ - p_, " bytes left): truncated or corrupt");
    l->data = p_;
    p_ += l->size;
    if (open && l->size > 0) l->d = std::make_unique<Decoder>(l->data, l->size, name_);
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
  const std::string* name_;
};


// Layered items after the point: RGB14 (one layer), RGBNIR14 (RGB and NIR layers) and BYTE14
// (one layer per byte). Each keeps, per scanner channel, its models and the last item.
class LayeredItem {
 public:
  virtual ~LayeredItem() = default;
  std::vector<Layer> layers;
  virtual void Init(const uint8_t* item, uint32_t context) = 0;
  virtual void Read(uint8_t* item, uint32_t context) = 0;
};


// The layered item after POINT14 of this type: RGB14, RGBNIR14 or BYTE14 (version 3).
std::unique_ptr<LayeredItem> MakeLayeredItem(uint16_t type, int size);

}  // namespace dimkit::io::laz
