// The chunk table at the end of a chunked LAZ file: each chunk's byte size (and point count when
// the chunk size is variable), each entry coded as its correction to the one before.
#include "core/error.h"
#include "io/laz.h"
#include "io/laz/decoder.h"
#include "io/little_endian.h"

namespace dimkit::io {
using namespace laz;

LazChunkTable DecodeLazChunkTable(const uint8_t* t, size_t size, bool variable, const std::string& name) {
  DIMKIT_REQUIRE(size >= 8, name, ": LAZ chunk table truncated (", size, " bytes)");
  const uint32_t version = GetLe<uint32_t>(t), n = GetLe<uint32_t>(t + 4);
  DIMKIT_REQUIRE(version == 0, name, ": LAZ chunk table version ", version, " is unknown (expected 0)");
  DIMKIT_REQUIRE(n < (1u << 26), name, ": LAZ chunk table claims ", n, " chunks");
  LazChunkTable table;
  table.bytes.resize(n);
  if (variable) table.points.resize(n);
  if (n == 0) return table;
  Decoder d(t + 8, size - 8, &name);
  IntegerDecoder ic(32, 2);
  ic.Init();
  // Each entry is predicted by the one before (context 0 for point counts, 1 for byte sizes).
  int32_t prev_points = 0, prev_bytes = 0;
  for (uint32_t i = 0; i < n; ++i) {
    if (variable) table.points[i] = uint32_t(prev_points = ic.Decompress(&d, prev_points, 0));
    table.bytes[i] = uint32_t(prev_bytes = ic.Decompress(&d, prev_bytes, 1));
  }
  return table;
}

}  // namespace dimkit::io
