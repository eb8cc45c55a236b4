// LAS 1.0-1.4 reader and writer, written here: no Debian package reads LAS.
//
// The reader streams point records in chunks (bounded memory for any file size), steps by the
// header's record length (so extra bytes are skipped), uses the 64-bit counts of LAS 1.4, and
// applies scale and offset in double. Every malformed header is an InputError naming the file
// and the field. LAZ files are decoded chunk by chunk through io/laz.h (point formats 0-5 with
// LASzip's version 2 items); others are refused with a message naming what is not supported.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "io/laz.h"

namespace dimkit::io {

struct LasHeader {
  uint8_t version_major = 1, version_minor = 2;
  uint16_t file_source_id = 0, global_encoding = 0;
  std::string system_identifier, generating_software;
  uint16_t creation_day = 0, creation_year = 0;
  uint16_t header_size = 0;
  uint32_t offset_to_point_data = 0;
  uint32_t number_of_vlrs = 0;
  uint8_t point_format = 0;
  uint16_t record_length = 0;
  uint64_t point_count = 0;
  std::array<uint64_t, 15> points_by_return{};
  std::array<double, 3> scale{}, offset{}, min{}, max{};
  std::array<uint8_t, 16> guid{};
  uint64_t waveform_start = 0, evlr_start = 0;  // LAS 1.3 / 1.4
  uint32_t evlr_count = 0;                      // LAS 1.4
  uint64_t file_size = 0;  // of the file the header was read from
  bool compressed = false; // LAZ: the point format byte had its high bits set
};

// Smallest record of each point data format 0-10, in bytes.
int LasMinimumRecordLength(int point_format);

// Parses and validates a header from the first bytes of a file. `size` is the whole file size
// (used to check offsets and counts); `name` is used in messages.
LasHeader ParseLasHeader(const uint8_t* data, size_t available, uint64_t file_size,
                         const std::string& name);

// The header's bytes for LAS 1.2 (227 bytes) or 1.4 (375), from its fields. The legacy counts
// are written as LAS 1.4 asks: zero for point formats 6-10 and for counts above 2^32 - 1.
std::vector<uint8_t> EncodeLasHeader(const LasHeader& h);

// A variable length record (before the points) or, in LAS 1.4, an extended one (after them).
struct LasVlr {
  uint16_t reserved = 0;
  std::string user_id, description;
  uint16_t record_id = 0;
  std::vector<uint8_t> data;
  bool extended = false;
};
// Every VLR and EVLR of a LAS/LAZ file, in file order. InputError naming the file and the record
// when one runs past its region.
std::vector<LasVlr> ReadLasVlrs(const std::string& path, const LasHeader& h);

class LasReader : public PointStream {
 public:
  // LAZ chunks are decoded `threads` at a time (0: as many as --threads allows, at most 8).
  explicit LasReader(const std::string& path, int threads = 0);
  ~LasReader() override;
  LasReader(const LasReader&) = delete;
  LasReader& operator=(const LasReader&) = delete;

  const LasHeader& Header() const { return header_; }
  bool Next(size_t max_points, PointChunk* chunk) override;
  // The raw records (Header().record_length bytes each) of the next n points, decoded when the
  // file is LAZ; valid until the next call. Mixing with Next() is fine: both advance.
  const uint8_t* ReadRecords(size_t n);
  int64_t ExpectedCount() const override { return static_cast<int64_t>(header_.point_count); }
  std::string Name() const override { return path_; }

 private:
  std::string path_;
  LasHeader header_;
  std::FILE* file_ = nullptr;
  uint64_t read_ = 0;
  std::vector<uint8_t> buffer_;
  // LAZ: the compressor, each chunk's file offset and byte size, and the decoded records of
  // the current chunk.
  struct Laz;
  std::unique_ptr<Laz> laz_;
  int threads_ = 1;
  void OpenLaz(uint64_t file_size);
  void DecodeBatch(uint64_t done);
  const uint8_t* NextRecords(size_t n);
};

struct LasWriterOptions {
  // 2 -> LAS 1.2 point format 3; 4 -> LAS 1.4 point format 6.
  int version_minor = 4;
  // Coordinate resolution in metres (record = round((X - offset) / scale)).
  std::array<double, 3> scale{0.001, 0.001, 0.001};
  // Offset in metres; when unset, taken from the first chunk (rounded down to 1 km), which
  // keeps int32 records in range for tiles up to +/- 2000 km at 1 mm.
  bool has_offset = false;
  std::array<double, 3> offset{0, 0, 0};
  std::string crs_wkt;  // written as an OGC WKT VLR when non-empty
  std::string software = "dimkit";
  bool Check(std::string* error) const;
};

// Streams points into a LAS file; the header (count, bounds, returns) is completed by Close(),
// which then moves the file into place. Without Close() nothing appears at `path`.
class LasWriter {
 public:
  LasWriter(const std::string& path, const LasWriterOptions& options);
  ~LasWriter();
  void Write(const PointChunk& points);
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// `dimkit convert` for LAS/LAZ input: the points, decompressed, as LAS 1.4 with the same point
// format and every record byte for byte (extra bytes included), every VLR and EVLR except the
// ones that describe the compressed layout (laszip, COPC); bounds and return counts recomputed
// from the points. Written to a temporary name, then renamed.
struct LasConversion {
  uint64_t points = 0;
  int point_format = 0;
  size_t vlrs_kept = 0;
  std::vector<std::string> dropped;  // "user_id/record_id (why)"
};
LasConversion ConvertLasTo14(const std::string& in, const std::string& out, bool progress = false);

// Convenience: the whole cloud in one call.
void WriteLas(const std::string& path, const PointCloud& cloud,
              const LasWriterOptions& options = {});

}  // namespace dimkit::io
