// LASzip decompression, written here (no Debian package provides LASzip or laz-perf).
// The code in io/laz/, by layer as LASzip and laz-rs organise it: decoder.h (the arithmetic
// decoder and the integer decompressor), predictors.h, one file per item family with its
// versions (point10.cc, gps_time11.cc + gps_sequences.h, rgb12.cc + rgb.h, bytes.cc; point14.h,
// layered_bytes.cc), the registry of (item type, version) -> decoder (registry.cc), the
// point-wise and layered record readers, the VLR and the chunk table.
//
// Both LASzip compressors are decoded: the point-wise one of point formats 0-5 (items POINT10,
// GPSTIME11, RGB12 and BYTE in their version 1 and 2 codings; compressor 1 is one stream,
// compressor 2 independent chunks) and the layered, chunked one of formats 6-10 (POINT14,
// RGB14, RGBNIR14 and BYTE14, version 3), where each chunk holds one arithmetic-coded layer per
// field group and the predictors keep a context per scanner channel. Fixed and variable chunk
// sizes come from the chunk table, so a reader decodes one chunk at a time (bounded memory) and
// chunks can be decoded in parallel. The arithmetic decoder follows Amir Said's FastAC, as
// LASzip uses it. Waveform packets (formats 4, 5, 9, 10) are refused by name.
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

struct LazChunkTable {
  std::vector<uint64_t> bytes;   // per chunk
  std::vector<uint64_t> points;  // per chunk, only for variable chunk sizes
};

// The chunk table at `table` (its u32 version, u32 count and the arithmetic-coded entries):
// each chunk's byte size and, when `variable` (chunk_size 0xFFFFFFFF), its point count.
// InputError naming `name` when it is malformed.
LazChunkTable DecodeLazChunkTable(const uint8_t* table, size_t size, bool variable, const std::string& name);

}  // namespace dimkit::io
