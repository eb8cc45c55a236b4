// The items of LASzip's point-wise compressor and how a decoder is made for each (type,
// version); the layered compressor's items are in layered.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "io/laz/decoder.h"

namespace dimkit::io::laz {

// Item types of the LASzip VLR.
enum ItemType : uint16_t { kByte = 0, kPoint10 = 6, kGpsTime11 = 7, kRgb12 = 8, kPoint14 = 10, kRgb14 = 11,
                           kRgbNir14 = 12, kWavePacket14 = 13, kByte14 = 14, kWavePacket13 = 9 };

// The item's name as LASzip writes it ("POINT10"), for messages.
const char* ItemName(uint16_t type);

// One item of the point-wise compressor (formats 0-5): its first record raw, then one decode per
// point, each from the item's last value.
class ItemDecoder {
 public:
  virtual ~ItemDecoder() = default;
  virtual void Init(const uint8_t* item) = 0;
  virtual void Read(Decoder* d, uint8_t* item) = 0;
};

// The point-wise item decoder of (type, version): the registry of io/laz/registry.cc.
// InputError for what ParseLazVlr would have refused.
std::unique_ptr<ItemDecoder> MakeItemDecoder(uint16_t type, uint16_t version, uint16_t size, const std::string& name);

// Each family's decoders, by version (1 or 2).
std::unique_ptr<ItemDecoder> MakePoint10Decoder(uint16_t version);
std::unique_ptr<ItemDecoder> MakeGpsTime11Decoder(uint16_t version);
std::unique_ptr<ItemDecoder> MakeRgb12Decoder(uint16_t version);
std::unique_ptr<ItemDecoder> MakeBytesDecoder(uint16_t version, int size);

}  // namespace dimkit::io::laz
