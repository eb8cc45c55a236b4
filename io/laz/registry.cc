// Which decoder reads which item: the registry keyed by (item type, version).
#include <memory>

#include "core/error.h"
#include "io/laz/items.h"

namespace dimkit::io::laz {

const char* ItemName(uint16_t t) {
  switch (t) {
    case kByte: return "BYTE";
    case kPoint10: return "POINT10";
    case kGpsTime11: return "GPSTIME11";
    case kRgb12: return "RGB12";
    case kWavePacket13: return "WAVEPACKET13";
    case kPoint14: return "POINT14";
    case kRgb14: return "RGB14";
    case kRgbNir14: return "RGBNIR14";
    case kWavePacket14: return "WAVEPACKET14";
    case kByte14: return "BYTE14";
    default: return "unknown";
  }
}

namespace {

struct Entry {
  uint16_t type, version;
  std::unique_ptr<ItemDecoder> (*make)(int size);
};

// Point-wise items; the layered ones (version 3) are made by MakeLayeredItem.
const Entry kRegistry[] = {
    {kPoint10, 1, [](int) { return MakePoint10Decoder(1); }},
    {kPoint10, 2, [](int) { return MakePoint10Decoder(2); }},
    {kGpsTime11, 1, [](int) { return MakeGpsTime11Decoder(1); }},
    {kGpsTime11, 2, [](int) { return MakeGpsTime11Decoder(2); }},
    {kRgb12, 1, [](int) { return MakeRgb12Decoder(1); }},
    {kRgb12, 2, [](int) { return MakeRgb12Decoder(2); }},
    {kByte, 1, [](int size) { return MakeBytesDecoder(1, size); }},
    {kByte, 2, [](int size) { return MakeBytesDecoder(2, size); }},
};

}  // namespace

std::unique_ptr<ItemDecoder> MakeItemDecoder(uint16_t type, uint16_t version, uint16_t size, const std::string& name) {
  for (const Entry& e : kRegistry)
    if (e.type == type && e.version == version) return e.make(size);
  throw InputError(StrCat(name, ": LAZ item ", ItemName(type), " version ", version, " has no decoder"));
}

}  // namespace dimkit::io::laz
