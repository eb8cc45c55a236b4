// The "laszip encoded" VLR (record 22204): the compressor, the chunk size and the items.
#include "core/error.h"
#include "io/laz.h"
#include "io/laz/items.h"
#include "io/laz/readers.h"
#include "io/little_endian.h"

namespace dimkit::io {
using namespace laz;

int LazInfo::RecordLength() const {
  int n = 0;
  for (const LazItem& it : items) n += it.size;
  return n;
}

LazInfo ParseLazVlr(const uint8_t* d, size_t size, const std::string& name) {
  DIMKIT_REQUIRE(size >= 34, name, ": the laszip VLR holds ", size, " bytes, expected at least 34");
  LazInfo info;
  info.compressor = GetLe<uint16_t>(d);
  info.coder = GetLe<uint16_t>(d + 2);
  info.version_major = d[4];
  info.version_minor = d[5];
  info.chunk_size = GetLe<uint32_t>(d + 12);
  const uint16_t n = GetLe<uint16_t>(d + 32);
  DIMKIT_REQUIRE(size >= 34 + 6u * n, name, ": the laszip VLR lists ", n, " items but holds ", size, " bytes");
  for (uint16_t i = 0; i < n; ++i) {
    const uint8_t* p = d + 34 + 6 * i;
    info.items.push_back({GetLe<uint16_t>(p), GetLe<uint16_t>(p + 2), GetLe<uint16_t>(p + 4)});
  }
  DIMKIT_REQUIRE(info.coder == 0, name, ": LAZ coder ", info.coder, " is unknown (expected 0, arithmetic)");
  DIMKIT_REQUIRE(info.compressor >= 1 && info.compressor <= 3, name, ": LAZ compressor ", info.compressor,
                 " is unknown (expected 1 or 2, point-wise, or 3, layered)");
  DIMKIT_REQUIRE(!info.items.empty(), name, ": the laszip VLR lists no items");
  const bool layered = info.compressor == 3;
  for (const LazItem& it : info.items) {
    DIMKIT_REQUIRE(it.type != kWavePacket13 && it.type != kWavePacket14, name, ": LAZ item ", ItemName(it.type),
                   " (waveform packets, point formats 4, 5, 9, 10) is not supported; decompress with "
                   "'laszip -i in.laz -o out.las'");
    const bool legacy = it.type == kPoint10 || it.type == kGpsTime11 || it.type == kRgb12 || it.type == kByte;
    const bool extended = it.type == kPoint14 || it.type == kRgb14 || it.type == kRgbNir14 || it.type == kByte14;
    DIMKIT_REQUIRE(legacy || extended, name, ": LAZ item type ", it.type, " is unknown");
    DIMKIT_REQUIRE(layered == extended, name, ": LAZ item ", ItemName(it.type),
                   layered ? " in a layered (compressor 3) file: expected POINT14, RGB14, RGBNIR14 or BYTE14"
                           : " in a point-wise (compressor 1 or 2) file: expected POINT10, GPSTIME11, RGB12 or BYTE");
    if (extended) {
      DIMKIT_REQUIRE(it.version == 3, name, ": LAZ item ", ItemName(it.type), " version ", it.version,
                     " is not supported (version 3 is; decompress with 'laszip -i in.laz -o out.las')");
    } else {
      DIMKIT_REQUIRE(it.version == 1 || it.version == 2, name, ": LAZ item ", ItemName(it.type), " version ",
                     it.version, " is not supported (versions 1 and 2 are)");
    }
    const int want = it.type == kPoint10 ? 20 : it.type == kGpsTime11 ? 8 : it.type == kRgb12 || it.type == kRgb14 ? 6
                   : it.type == kPoint14 ? 30 : it.type == kRgbNir14 ? 8 : -1;
    DIMKIT_REQUIRE(want < 0 || it.size == want, name, ": LAZ item ", ItemName(it.type), " of ", it.size,
                   " bytes, expected ", want);
    DIMKIT_REQUIRE(it.size > 0, name, ": LAZ item ", ItemName(it.type), " of 0 bytes");
  }
  DIMKIT_REQUIRE(info.items[0].type == (layered ? kPoint14 : kPoint10), name, ": the first LAZ item is ",
                 ItemName(info.items[0].type), ", expected ", layered ? "POINT14" : "POINT10");
  for (size_t k = 1; k < info.items.size(); ++k)
    DIMKIT_REQUIRE(info.items[k].type != kPoint10 && info.items[k].type != kPoint14, name,
                   ": the laszip VLR lists a second point item");
  return info;
}

void DecodeLazChunk(const LazInfo& info, const uint8_t* data, size_t size, size_t count, uint8_t* records,
                    const std::string& name) {
  if (count == 0) return;
  if (info.compressor == 3) return DecodeLayeredChunk(info, data, size, count, records, name);
  DecodePointwiseChunk(info, data, size, count, records, name);
}

}  // namespace dimkit::io
