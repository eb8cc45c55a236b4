// LASzip decompression, written here (no Debian package provides LASzip or laz-perf).
//
// This first step decodes the point-wise chunked compressor of point formats 0-5 with LASzip's
// version 2 items (POINT10, GPSTIME11, RGB12, BYTE), the items LASzip has written since 2012:
// an adaptive arithmetic decoder (after Amir Said's FastAC, as LASzip uses it), integer
// correctors coded by their bit length, and the per-item predictors. Chunks are independent
// and located through the chunk table, so a reader decodes one chunk at a time (bounded memory).
// Not yet: the layered compressor of formats 6-10 (v3 items), v1 items; both are refused with a
// message naming the item.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dimkit::io {

struct LazItem {
  uint16_t type = 0, size = 0, version = 0;
};

struct LazInfo {
  uint16_t compressor = 0;  // 1 point-wise, 2 point-wise chunked, 3 layered chunked
  uint16_t coder = 0;       // 0 arithmetic
  uint8_t version_major = 0, version_minor = 0;
  uint32_t chunk_size = 0;  // points per chunk; 0xFFFFFFFF = variable
  std::vector<LazItem> items;
  int RecordLength() const;
};

// The payload of the "laszip encoded" VLR (record 22204). InputError naming `name` when it is
// short or describes what this decoder does not handle (the message says what).
LazInfo ParseLazVlr(const uint8_t* data, size_t size, const std::string& name);

// Decodes the points of one chunk: `count` records of info.RecordLength() bytes into `records`
// from the chunk's bytes. InputError naming `name` when the bytes run out (truncated or corrupt
// chunk).
void DecodeLazChunk(const LazInfo& info, const uint8_t* data, size_t size, size_t count, uint8_t* records,
                    const std::string& name);

// The chunk table at `table` (its u32 version, u32 count and the arithmetic-coded byte sizes):
// the byte size of each chunk. InputError naming `name` when it is malformed.
std::vector<uint64_t> DecodeLazChunkTable(const uint8_t* table, size_t size, const std::string& name);

}  // namespace dimkit::io
