#include "io/las.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <thread>

#include <tbb/global_control.h>

#include "core/error.h"
#include "core/progress.h"
#include "io/atomic_file.h"
#include "io/little_endian.h"

namespace dimkit::io {
namespace {


template <typename T>
void Put(std::vector<uint8_t>* buf, size_t at, T value) {
  std::memcpy(buf->data() + at, &value, sizeof(T));
}

std::string FixedString(const uint8_t* p, size_t n) {
  std::string s(reinterpret_cast<const char*>(p), n);
  s.erase(std::find(s.begin(), s.end(), '\0'), s.end());
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

uint16_t MinimumHeaderSize(int minor) { return minor <= 2 ? 227 : (minor == 3 ? 235 : 375); }

constexpr size_t kLegacyHeaderSize = 227;
constexpr size_t kHeader14Size = 375;

}  // namespace

int LasMinimumRecordLength(int f) {
  static constexpr int kLengths[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  return (f >= 0 && f <= 10) ? kLengths[f] : -1;
}

LasHeader ParseLasHeader(const uint8_t* d, size_t available, uint64_t file_size,
                         const std::string& name) {
  DIMKIT_REQUIRE(available >= 4 && std::memcmp(d, "LASF", 4) == 0, name,
                 ": field 'file_signature': expected 'LASF', this is not a LAS file");
  DIMKIT_REQUIRE(available >= kLegacyHeaderSize, name, ": truncated header: the file has ",
                 file_size, " bytes, a LAS header needs at least ", kLegacyHeaderSize);
  LasHeader h;
  h.file_size = file_size;
  h.file_source_id = GetLe<uint16_t>(d + 4);
  h.global_encoding = GetLe<uint16_t>(d + 6);
  h.version_major = d[24];
  h.version_minor = d[25];
  DIMKIT_REQUIRE(h.version_major == 1 && h.version_minor <= 4, name,
                 ": field 'version': expected 1.0 to 1.4, got ", int(h.version_major), ".",
                 int(h.version_minor));
  std::memcpy(h.guid.data(), d + 8, 16);
  h.system_identifier = FixedString(d + 26, 32);
  h.generating_software = FixedString(d + 58, 32);
  h.creation_day = GetLe<uint16_t>(d + 90);
  h.creation_year = GetLe<uint16_t>(d + 92);
  h.header_size = GetLe<uint16_t>(d + 94);
  h.offset_to_point_data = GetLe<uint32_t>(d + 96);
  h.number_of_vlrs = GetLe<uint32_t>(d + 100);
  const uint8_t format_byte = d[104];
  h.record_length = GetLe<uint16_t>(d + 105);
  const uint32_t legacy_count = GetLe<uint32_t>(d + 107);
  for (int i = 0; i < 5; ++i) h.points_by_return[i] = GetLe<uint32_t>(d + 111 + 4 * i);
  for (int k = 0; k < 3; ++k) {
    h.scale[k] = GetLe<double>(d + 131 + 8 * k);
    h.offset[k] = GetLe<double>(d + 155 + 8 * k);
    h.max[k] = GetLe<double>(d + 179 + 16 * k);
    h.min[k] = GetLe<double>(d + 187 + 16 * k);
  }

  // LAZ marks compression in the two high bits of the point format byte (bit 7; some writers
  // set bit 6 too).
  h.compressed = (format_byte & 0xC0) != 0;
  h.point_format = format_byte & 0x3F;
  DIMKIT_REQUIRE(h.point_format <= 10, name, ": field 'point_data_format': expected 0 to 10, got ",
                 int(h.point_format));
  DIMKIT_REQUIRE(h.point_format <= 5 || h.version_minor >= 4, name,
                 ": field 'point_data_format': format ", int(h.point_format),
                 " needs LAS 1.4, the header says 1.", int(h.version_minor));

  const uint16_t min_header = MinimumHeaderSize(h.version_minor);
  DIMKIT_REQUIRE(h.header_size >= min_header, name, ": field 'header_size': LAS 1.",
                 int(h.version_minor), " needs at least ", min_header, " bytes, got ",
                 h.header_size);
  DIMKIT_REQUIRE(h.header_size <= file_size && available >= min_header, name,
                 ": truncated header: header_size is ", h.header_size, " bytes, the file has ",
                 file_size);
  DIMKIT_REQUIRE(h.offset_to_point_data >= h.header_size && h.offset_to_point_data <= file_size,
                 name, ": field 'offset_to_point_data': ", h.offset_to_point_data,
                 " is outside the file (header ends at ", h.header_size, ", file size ",
                 file_size, ")");
  const int min_record = LasMinimumRecordLength(h.point_format);
  DIMKIT_REQUIRE(h.record_length >= min_record, name,
                 ": field 'point_data_record_length': format ", int(h.point_format),
                 " needs at least ", min_record, " bytes, got ", h.record_length);

  h.point_count = legacy_count;
  if (h.version_minor >= 3) h.waveform_start = GetLe<uint64_t>(d + 227);
  if (h.version_minor >= 4) {
    h.evlr_start = GetLe<uint64_t>(d + 235);
    h.evlr_count = GetLe<uint32_t>(d + 243);
    const uint64_t count64 = GetLe<uint64_t>(d + 247);
    for (int i = 0; i < 15; ++i) h.points_by_return[i] = GetLe<uint64_t>(d + 255 + 8 * i);
    DIMKIT_REQUIRE(legacy_count == 0 || legacy_count == count64, name,
                   ": field 'legacy_number_of_point_records' (", legacy_count,
                   ") disagrees with 'number_of_point_records' (", count64, ")");
    h.point_count = count64;
  }
  for (int k = 0; k < 3; ++k) {
    DIMKIT_REQUIRE(std::isfinite(h.scale[k]) && h.scale[k] != 0, name, ": field '",
                   "xyz"[k], "_scale_factor': expected a non-zero number, got ", h.scale[k]);
    DIMKIT_REQUIRE(std::isfinite(h.offset[k]), name, ": field '", "xyz"[k],
                   "_offset': not a finite number");
  }
  const uint64_t data_bytes = file_size - h.offset_to_point_data;
  DIMKIT_REQUIRE(h.compressed || h.point_count <= data_bytes / h.record_length, name,
                 ": field 'number_of_point_records': the header states ", h.point_count,
                 " points of ", h.record_length, " bytes, the file holds ", data_bytes,
                 " bytes of point data (", data_bytes / h.record_length,
                 " points): truncated file or wrong count");
  return h;
}

LasReader::LasReader(const std::string& path, int threads) : path_(path) {
  // Decoder threads follow --threads (TBB's global limit, every core by default), at most 8:
  // beyond that the file's read, not the decoding, sets the pace.
  threads_ = threads > 0 ? threads
                         : int(std::clamp<size_t>(
                               tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), 1, 8));
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  DIMKIT_REQUIRE(!ec, path, ": cannot open (", ec.message(), ")");
  file_ = std::fopen(path.c_str(), "rb");
  DIMKIT_REQUIRE(file_ != nullptr, path, ": cannot open for reading");
  uint8_t head[kHeader14Size] = {};
  const size_t got = std::fread(head, 1, sizeof(head), file_);
  header_ = ParseLasHeader(head, got, size, path);
  if (header_.compressed) {
    try {
      OpenLaz(size);
    } catch (...) {
      std::fclose(file_);
      file_ = nullptr;
      throw;
    }
    return;
  }
  DIMKIT_REQUIRE(std::fseek(file_, static_cast<long>(header_.offset_to_point_data), SEEK_SET) == 0,
                 path, ": cannot seek to the point data");
}

struct LasReader::Laz {
  LazInfo info;
  std::vector<uint64_t> starts, sizes, counts;  // per chunk: file offset, bytes and points
  size_t chunk = 0;                             // next chunk to decode
  // A batch of chunks decoded together (one per thread), served in order: memory stays bounded
  // by threads x chunk size.
  std::vector<std::vector<uint8_t>> records;
  size_t batch = 0, served = 0;  // current chunk of the batch, records of it handed out
};

namespace {
std::vector<uint8_t> ReadAt(std::FILE* f, uint64_t offset, uint64_t n, const std::string& path, const char* what) {
  std::vector<uint8_t> b(n);
  DIMKIT_REQUIRE(std::fseek(f, long(offset), SEEK_SET) == 0 && std::fread(b.data(), 1, n, f) == n, path,
                 ": truncated file: cannot read ", what, " (", n, " bytes at ", offset, ")");
  return b;
}
}  // namespace

void LasReader::OpenLaz(uint64_t file_size) {
  laz_ = std::make_unique<Laz>();
  // The laszip VLR among the VLRs between the header and the point data.
  uint64_t pos = header_.header_size;
  bool found = false;
  for (uint32_t i = 0; i < header_.number_of_vlrs && pos + 54 <= header_.offset_to_point_data; ++i) {
    const std::vector<uint8_t> vh = ReadAt(file_, pos, 54, path_, "a VLR header");
    const uint16_t record_id = GetLe<uint16_t>(vh.data() + 18), length = GetLe<uint16_t>(vh.data() + 20);
    const std::string user(reinterpret_cast<const char*>(vh.data() + 2), strnlen(reinterpret_cast<const char*>(vh.data() + 2), 16));
    DIMKIT_REQUIRE(pos + 54 + length <= header_.offset_to_point_data, path_, ": VLR ", i, " (", user,
                   ") runs past the point data");
    if (user == "laszip encoded" && record_id == 22204) {
      const std::vector<uint8_t> payload = ReadAt(file_, pos + 54, length, path_, "the laszip VLR");
      laz_->info = ParseLazVlr(payload.data(), payload.size(), path_);
      found = true;
    }
    pos += 54 + length;
  }
  DIMKIT_REQUIRE(found, path_, ": LAZ (compressed point format byte) but no laszip VLR (user 'laszip encoded', record 22204)");
  DIMKIT_REQUIRE(laz_->info.RecordLength() == header_.record_length, path_, ": the laszip items make ",
                 laz_->info.RecordLength(), "-byte records, the header says ", header_.record_length);
  const uint64_t n = header_.point_count;
  if (n == 0) return;
  if (laz_->info.compressor == 1) {
    // Point-wise without chunks: one stream of every point, decoded whole (bounded as chunks are).
    DIMKIT_REQUIRE(n <= 10000000u, path_, ": unchunked LAZ of ", n, " points: at most 10 million are read");
    laz_->info.chunk_size = uint32_t(n);
    laz_->counts = {n};
    laz_->starts = {header_.offset_to_point_data};
    laz_->sizes = {file_size - header_.offset_to_point_data};
    return;
  }
  const bool variable = laz_->info.chunk_size == 0xFFFFFFFFu;
  DIMKIT_REQUIRE(variable || laz_->info.chunk_size > 0, path_, ": LAZ chunk size 0 in a chunked file");
  // A chunk is decoded whole: bound it (LASzip writes 50 000; a corrupt VLR could say 4e9).
  constexpr uint64_t kMaxChunk = 10000000u;
  DIMKIT_REQUIRE(variable || laz_->info.chunk_size <= kMaxChunk, path_, ": LAZ chunk size ", laz_->info.chunk_size,
                 " points is implausible (LASzip writes 50000; at most 10 million are read)");
  const std::vector<uint8_t> ptr = ReadAt(file_, header_.offset_to_point_data, 8, path_, "the chunk table offset");
  int64_t table = GetLe<int64_t>(ptr.data());
  if (table == -1) {
    // Written to a stream that could not seek back: the offset is in the file's last 8 bytes.
    const std::vector<uint8_t> tail = ReadAt(file_, file_size - 8, 8, path_, "the chunk table offset at the end");
    table = GetLe<int64_t>(tail.data());
  }
  const uint64_t first = header_.offset_to_point_data + 8;
  DIMKIT_REQUIRE(table > int64_t(first) && uint64_t(table) < file_size, path_, ": the LAZ chunk table offset ", table,
                 " is outside the file (a writer interrupted before writing it?)");
  const std::vector<uint8_t> t = ReadAt(file_, uint64_t(table), file_size - uint64_t(table), path_, "the chunk table");
  LazChunkTable ct = DecodeLazChunkTable(t.data(), t.size(), variable, path_);
  laz_->sizes = std::move(ct.bytes);
  uint64_t listed = 0;
  for (size_t c = 0; c < laz_->sizes.size(); ++c) {
    const uint64_t points = variable ? ct.points[c] : std::min<uint64_t>(laz_->info.chunk_size, n - std::min(n, listed));
    DIMKIT_REQUIRE(points <= kMaxChunk, path_, ": LAZ chunk ", c, " of ", points,
                   " points is implausible (at most 10 million are read)");
    laz_->counts.push_back(points);
    listed += points;
  }
  DIMKIT_REQUIRE(listed >= n, path_, ": the LAZ chunk table lists ", laz_->sizes.size(), " chunks of ", listed,
                 " points in all, the header says ", n);
  uint64_t at = first;
  for (uint64_t s : laz_->sizes) {
    laz_->starts.push_back(at);
    at += s;
    DIMKIT_REQUIRE(at <= uint64_t(table), path_, ": corrupt LAZ chunk table: chunk ", laz_->starts.size() - 1,
                   " runs past the table at ", table);
  }
}

const uint8_t* LasReader::NextRecords(size_t n) {
  const size_t rec = header_.record_length;
  if (!laz_) {
    buffer_.resize(n * rec);
    const size_t got = std::fread(buffer_.data(), rec, n, file_);
    DIMKIT_REQUIRE(got == n, path_, ": truncated point data: point ", read_ + got, " of ", header_.point_count,
                   " could not be read");
    return buffer_.data();
  }
  // Records from decoded chunks, decoding the next batch when the current one is used up.
  buffer_.resize(n * rec);
  size_t filled = 0;
  Laz& z = *laz_;
  while (filled < n) {
    if (z.batch == z.records.size()) DecodeBatch(read_ + filled);
    const std::vector<uint8_t>& chunk = z.records[z.batch];
    const size_t available = chunk.size() / rec - z.served;
    const size_t take = std::min(n - filled, available);
    std::memcpy(buffer_.data() + filled * rec, chunk.data() + z.served * rec, take * rec);
    z.served += take;
    filled += take;
    if (z.served * rec == chunk.size()) ++z.batch, z.served = 0;
  }
  return buffer_.data();
}

void LasReader::DecodeBatch(uint64_t done) {
  Laz& z = *laz_;
  const size_t rec = header_.record_length;
  DIMKIT_REQUIRE(z.chunk < z.starts.size(), path_, ": LAZ chunks end before the header's ", header_.point_count,
                 " points");
  const size_t batch = std::min<size_t>(size_t(threads_), z.starts.size() - z.chunk);
  std::vector<std::vector<uint8_t>> bytes(batch);
  z.records.resize(batch);
  std::vector<std::string> names(batch);
  uint64_t first = done;
  std::vector<size_t> counts(batch);
  for (size_t b = 0; b < batch; ++b) {
    const size_t c = z.chunk + b;
    counts[b] = size_t(std::min<uint64_t>(z.counts[c], header_.point_count - std::min(header_.point_count, first)));
    first += counts[b];
    bytes[b] = ReadAt(file_, z.starts[c], z.sizes[c], path_, "a LAZ chunk");
    z.records[b].resize(counts[b] * rec);
    names[b] = StrCat(path_, " (chunk ", c, ")");
  }
  // Chunks are independent streams: decode them side by side, and rethrow the first failure.
  std::vector<std::exception_ptr> errors(batch);
  auto decode = [&](size_t b) {
    try {
      DecodeLazChunk(z.info, bytes[b].data(), bytes[b].size(), counts[b], z.records[b].data(), names[b]);
    } catch (...) {
      errors[b] = std::current_exception();
    }
  };
  std::vector<std::thread> workers;
  for (size_t b = 1; b < batch; ++b) workers.emplace_back(decode, b);
  decode(0);
  for (std::thread& w : workers) w.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  z.chunk += batch;
  z.batch = 0;
  z.served = 0;
  // Empty chunks (possible with variable sizes) are skipped.
  while (z.batch < z.records.size() && z.records[z.batch].empty()) ++z.batch;
}

const uint8_t* LasReader::ReadRecords(size_t n) {
  DIMKIT_REQUIRE(n <= header_.point_count - read_, path_, ": asked for ", n, " records, ",
                 header_.point_count - read_, " remain");
  const uint8_t* p = NextRecords(n);
  read_ += n;
  return p;
}

LasReader::~LasReader() {
  if (file_) std::fclose(file_);
}

bool LasReader::Next(size_t max_points, PointChunk* chunk) {
  const uint64_t remaining = header_.point_count - read_;
  const size_t n = static_cast<size_t>(std::min<uint64_t>(remaining, max_points));
  chunk->Resize(n);
  if (n == 0) return false;
  const size_t rec = header_.record_length;
  const uint8_t* p = NextRecords(n);
  const double sx = header_.scale[0], sy = header_.scale[1], sz = header_.scale[2];
  const double ox = header_.offset[0], oy = header_.offset[1], oz = header_.offset[2];
  double* x = chunk->x.data();
  double* y = chunk->y.data();
  double* z = chunk->z.data();
  uint16_t* intensity = chunk->intensity.data();
  uint8_t* cls = chunk->classification.data();
  uint8_t* ret = chunk->return_number.data();
  uint8_t* nret = chunk->number_of_returns.data();
  // Two loops rather than a branch per point: the legacy (0-5) and extended (6-10) layouts
  // differ only in where the return bits and the class live.
  if (header_.point_format <= 5) {
    for (size_t i = 0; i < n; ++i, p += rec) {
      x[i] = GetLe<int32_t>(p) * sx + ox;
      y[i] = GetLe<int32_t>(p + 4) * sy + oy;
      z[i] = GetLe<int32_t>(p + 8) * sz + oz;
      intensity[i] = GetLe<uint16_t>(p + 12);
      ret[i] = p[14] & 0x07;
      nret[i] = (p[14] >> 3) & 0x07;
      cls[i] = p[15] & 0x1F;
    }
  } else {
    for (size_t i = 0; i < n; ++i, p += rec) {
      x[i] = GetLe<int32_t>(p) * sx + ox;
      y[i] = GetLe<int32_t>(p + 4) * sy + oy;
      z[i] = GetLe<int32_t>(p + 8) * sz + oz;
      intensity[i] = GetLe<uint16_t>(p + 12);
      ret[i] = p[14] & 0x0F;
      nret[i] = p[14] >> 4;
      cls[i] = p[16];
    }
  }
  read_ += n;
  return true;
}

std::vector<uint8_t> EncodeLasHeader(const LasHeader& h) {
  const bool v14 = h.version_minor >= 4;
  std::vector<uint8_t> b(v14 ? kHeader14Size : kLegacyHeaderSize, 0);
  std::memcpy(b.data(), "LASF", 4);
  PutLe<uint16_t>(b.data() + 4, h.file_source_id);
  PutLe<uint16_t>(b.data() + 6, h.global_encoding);
  std::memcpy(b.data() + 8, h.guid.data(), 16);
  b[24] = 1;
  b[25] = h.version_minor;
  std::memcpy(b.data() + 26, h.system_identifier.data(), std::min<size_t>(31, h.system_identifier.size()));
  std::memcpy(b.data() + 58, h.generating_software.data(), std::min<size_t>(31, h.generating_software.size()));
  PutLe<uint16_t>(b.data() + 90, h.creation_day);
  PutLe<uint16_t>(b.data() + 92, h.creation_year);
  PutLe<uint16_t>(b.data() + 94, uint16_t(b.size()));
  PutLe<uint32_t>(b.data() + 96, h.offset_to_point_data);
  PutLe<uint32_t>(b.data() + 100, h.number_of_vlrs);
  b[104] = h.point_format;
  PutLe<uint16_t>(b.data() + 105, h.record_length);
  const bool legacy = h.point_format <= 5 && h.point_count <= std::numeric_limits<uint32_t>::max();
  PutLe<uint32_t>(b.data() + 107, legacy ? uint32_t(h.point_count) : 0);
  for (int i = 0; i < 5; ++i) PutLe<uint32_t>(b.data() + 111 + 4 * i, legacy ? uint32_t(h.points_by_return[i]) : 0);
  for (int k = 0; k < 3; ++k) {
    PutLe<double>(b.data() + 131 + 8 * k, h.scale[k]);
    PutLe<double>(b.data() + 155 + 8 * k, h.offset[k]);
    PutLe<double>(b.data() + 179 + 16 * k, h.max[k]);
    PutLe<double>(b.data() + 187 + 16 * k, h.min[k]);
  }
  if (v14) {
    PutLe<uint64_t>(b.data() + 227, h.waveform_start);
    PutLe<uint64_t>(b.data() + 235, h.evlr_start);
    PutLe<uint32_t>(b.data() + 243, h.evlr_count);
    PutLe<uint64_t>(b.data() + 247, h.point_count);
    for (int i = 0; i < 15; ++i) PutLe<uint64_t>(b.data() + 255 + 8 * i, h.points_by_return[i]);
  }
  return b;
}

std::vector<LasVlr> ReadLasVlrs(const std::string& path, const LasHeader& h) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  DIMKIT_REQUIRE(f != nullptr, path, ": cannot open for reading");
  std::vector<LasVlr> out;
  try {
    uint64_t pos = h.header_size;
    for (uint32_t i = 0; i < h.number_of_vlrs; ++i) {
      DIMKIT_REQUIRE(pos + 54 <= h.offset_to_point_data, path, ": VLR ", i, " of ", h.number_of_vlrs,
                     " starts past the point data (offset ", h.offset_to_point_data, ")");
      const std::vector<uint8_t> vh = ReadAt(f, pos, 54, path, "a VLR header");
      LasVlr v;
      v.reserved = GetLe<uint16_t>(vh.data());
      v.user_id = FixedString(vh.data() + 2, 16);
      v.record_id = GetLe<uint16_t>(vh.data() + 18);
      const uint16_t length = GetLe<uint16_t>(vh.data() + 20);
      v.description = FixedString(vh.data() + 22, 32);
      DIMKIT_REQUIRE(pos + 54 + length <= h.offset_to_point_data, path, ": VLR ", i, " (", v.user_id, "/",
                     v.record_id, ") of ", length, " bytes runs past the point data");
      v.data = ReadAt(f, pos + 54, length, path, "a VLR");
      out.push_back(std::move(v));
      pos += 54 + length;
    }
    uint64_t epos = h.evlr_start;
    for (uint32_t i = 0; i < h.evlr_count; ++i) {
      DIMKIT_REQUIRE(epos >= h.offset_to_point_data && epos + 60 <= h.file_size, path, ": EVLR ", i, " of ",
                     h.evlr_count, " starts at ", epos, ", outside the file (", h.file_size, " bytes)");
      const std::vector<uint8_t> vh = ReadAt(f, epos, 60, path, "an EVLR header");
      LasVlr v;
      v.extended = true;
      v.reserved = GetLe<uint16_t>(vh.data());
      v.user_id = FixedString(vh.data() + 2, 16);
      v.record_id = GetLe<uint16_t>(vh.data() + 18);
      const uint64_t length = GetLe<uint64_t>(vh.data() + 20);
      v.description = FixedString(vh.data() + 28, 32);
      DIMKIT_REQUIRE(length <= h.file_size - epos - 60, path, ": EVLR ", i, " (", v.user_id, "/", v.record_id,
                     ") of ", length, " bytes runs past the end of the file");
      v.data = ReadAt(f, epos + 60, length, path, "an EVLR");
      out.push_back(std::move(v));
      epos += 60 + length;
    }
  } catch (...) {
    std::fclose(f);
    throw;
  }
  std::fclose(f);
  return out;
}

namespace {
void PutFixed(std::vector<uint8_t>* b, size_t at, const std::string& s, size_t n) {
  std::memcpy(b->data() + at, s.data(), std::min(n, s.size()));
}

std::vector<uint8_t> EncodeVlr(const LasVlr& v) {
  const size_t head = v.extended ? 60 : 54;
  std::vector<uint8_t> b(head, 0);
  PutLe<uint16_t>(b.data(), v.reserved);
  PutFixed(&b, 2, v.user_id, 16);
  PutLe<uint16_t>(b.data() + 18, v.record_id);
  if (v.extended) {
    PutLe<uint64_t>(b.data() + 20, v.data.size());
    PutFixed(&b, 28, v.description, 32);
  } else {
    PutLe<uint16_t>(b.data() + 20, uint16_t(v.data.size()));
    PutFixed(&b, 22, v.description, 32);
  }
  b.insert(b.end(), v.data.begin(), v.data.end());
  return b;
}

void WriteAll(std::FILE* f, const std::vector<uint8_t>& b, const std::string& path) {
  if (!b.empty() && std::fwrite(b.data(), 1, b.size(), f) != b.size())
    throw Error(StrCat(path, ": write failed (disk full?)"));
}
}  // namespace

LasConversion ConvertLasTo14(const std::string& in, const std::string& out, bool progress) {
  LasReader reader(in);
  const LasHeader src = reader.Header();
  LasConversion report;
  report.points = src.point_count;
  report.point_format = src.point_format;
  // What describes the compressed layout would be false in an uncompressed file.
  std::vector<LasVlr> keep;
  for (LasVlr& v : ReadLasVlrs(in, src)) {
    if (v.user_id == "laszip encoded" && v.record_id == 22204) {
      report.dropped.push_back("laszip encoded/22204 (the compression, now undone)");
    } else if (v.user_id == "copc") {
      report.dropped.push_back(StrCat("copc/", v.record_id, " (COPC octree offsets into the compressed file)"));
    } else {
      // A VLR longer than 65535 bytes can only be an EVLR.
      if (!v.extended && v.data.size() > 65535) v.extended = true;
      keep.push_back(std::move(v));
    }
  }
  report.vlrs_kept = keep.size();
  LasHeader h = src;
  h.version_minor = 4;
  h.compressed = false;
  h.header_size = uint16_t(kHeader14Size);
  h.number_of_vlrs = 0;
  std::vector<uint8_t> vlr_bytes, evlr_bytes;
  for (const LasVlr& v : keep) {
    const std::vector<uint8_t> b = EncodeVlr(v);
    (v.extended ? evlr_bytes : vlr_bytes).insert((v.extended ? evlr_bytes : vlr_bytes).end(), b.begin(), b.end());
    if (!v.extended) ++h.number_of_vlrs;
  }
  h.evlr_count = uint32_t(keep.size() - h.number_of_vlrs);
  DIMKIT_REQUIRE(kHeader14Size + vlr_bytes.size() <= std::numeric_limits<uint32_t>::max(), in,
                 ": VLRs too large for a LAS header");
  h.offset_to_point_data = uint32_t(kHeader14Size + vlr_bytes.size());
  h.waveform_start = 0;  // waveform data (formats 4, 5, 9, 10) is not carried over
  if (h.point_format >= 6) h.global_encoding |= 0x10;  // WKT, which formats 6-10 require
  h.global_encoding &= uint16_t(~0x06);                // no internal or external waveform data

  AtomicOutput file(out);
  std::FILE* f = std::fopen(file.TempPath().c_str(), "wb");
  DIMKIT_REQUIRE(f != nullptr, out, ": cannot open for writing");
  try {
    WriteAll(f, EncodeLasHeader(h), out);
    WriteAll(f, vlr_bytes, out);
    // Records byte for byte; bounds and return counts from the records themselves.
    std::array<int64_t, 3> lo{}, hi{};
    lo.fill(std::numeric_limits<int64_t>::max());
    hi.fill(std::numeric_limits<int64_t>::min());
    h.points_by_return.fill(0);
    Progress bar(StrCat("convert ", std::filesystem::path(in).filename().string()), int64_t(src.point_count),
                 progress && Progress::DefaultEnabled());
    const size_t rec = src.record_length;
    for (uint64_t done = 0; done < src.point_count;) {
      const size_t n = size_t(std::min<uint64_t>(1 << 20, src.point_count - done));
      const uint8_t* p = reader.ReadRecords(n);
      for (size_t i = 0; i < n; ++i) {
        const uint8_t* r = p + i * rec;
        for (int k = 0; k < 3; ++k) {
          const int64_t v = GetLe<int32_t>(r + 4 * k);
          lo[k] = std::min(lo[k], v);
          hi[k] = std::max(hi[k], v);
        }
        const int ret = src.point_format >= 6 ? r[14] & 15 : r[14] & 7;
        if (ret >= 1) ++h.points_by_return[size_t(ret - 1)];
      }
      if (std::fwrite(p, rec, n, f) != n) throw Error(StrCat(out, ": write failed (disk full?)"));
      done += n;
      bar.Advance(int64_t(n));
    }
    bar.Done();
    for (int k = 0; k < 3; ++k) {
      h.min[k] = src.point_count ? double(lo[k]) * h.scale[k] + h.offset[k] : 0.0;
      h.max[k] = src.point_count ? double(hi[k]) * h.scale[k] + h.offset[k] : 0.0;
    }
    h.evlr_start = h.evlr_count ? h.offset_to_point_data + src.point_count * rec : 0;
    WriteAll(f, evlr_bytes, out);
    std::fseek(f, 0, SEEK_SET);
    WriteAll(f, EncodeLasHeader(h), out);
    const bool ok = std::fflush(f) == 0;
    std::fclose(f);
    f = nullptr;
    if (!ok) throw Error(StrCat(out, ": write failed"));
  } catch (...) {
    if (f) std::fclose(f);
    throw;
  }
  file.Commit();
  return report;
}

// ---------------------------------------------------------------------------------------------

bool LasWriterOptions::Check(std::string* error) const {
  if (version_minor != 2 && version_minor != 4) {
    *error = "version_minor must be 2 (LAS 1.2, format 3) or 4 (LAS 1.4, format 6)";
    return false;
  }
  for (double s : scale)
    if (!(s > 0) || !std::isfinite(s)) {
      *error = "scale must be positive";
      return false;
    }
  return true;
}

struct LasWriter::Impl {
  std::string path;
  LasWriterOptions options;
  std::unique_ptr<AtomicOutput> out;
  std::FILE* file = nullptr;
  uint64_t count = 0;
  std::array<uint64_t, 15> by_return{};
  std::array<double, 3> min{}, max{};
  uint32_t point_offset = 0;
  std::vector<uint8_t> buffer;
  bool closed = false;

  int Format() const { return options.version_minor == 4 ? 6 : 3; }
  int RecordLength() const { return LasMinimumRecordLength(Format()); }

  std::vector<uint8_t> Header() const {
    LasHeader h;
    h.version_minor = uint8_t(options.version_minor);
    // Bit 4: CRS given as WKT, required with formats 6-10.
    h.global_encoding = options.version_minor == 4 ? 0x10 : 0;
    h.system_identifier = "dimkit";
    h.generating_software = options.software;
    h.offset_to_point_data = point_offset;
    h.number_of_vlrs = options.crs_wkt.empty() ? 0 : 1;
    h.point_format = uint8_t(Format());
    h.record_length = uint16_t(RecordLength());
    h.point_count = count;
    h.points_by_return = by_return;
    h.scale = options.scale;
    h.offset = options.offset;
    if (count) h.min = min, h.max = max;
    return EncodeLasHeader(h);
  }

  std::vector<uint8_t> WktVlr() const {
    if (options.crs_wkt.empty()) return {};
    std::vector<uint8_t> v(54, 0);
    const std::string user_id = "LASF_Projection", description = "OGC WKT";
    std::copy(user_id.begin(), user_id.end(), v.begin() + 2);
    Put<uint16_t>(&v, 18, 2112);  // OGC coordinate system WKT
    Put<uint16_t>(&v, 20, static_cast<uint16_t>(options.crs_wkt.size() + 1));
    std::copy(description.begin(), description.end(), v.begin() + 22);
    v.insert(v.end(), options.crs_wkt.begin(), options.crs_wkt.end());
    v.push_back(0);
    return v;
  }
};

LasWriter::LasWriter(const std::string& path, const LasWriterOptions& options)
    : impl_(new Impl) {
  std::string error;
  DIMKIT_REQUIRE(options.Check(&error), path, ": LAS writer: ", error);
  DIMKIT_REQUIRE(options.crs_wkt.size() < 65000, path, ": CRS WKT too long for a VLR");
  impl_->path = path;
  impl_->options = options;
  impl_->out = std::make_unique<AtomicOutput>(path);
  impl_->file = std::fopen(impl_->out->TempPath().c_str(), "wb");
  DIMKIT_REQUIRE(impl_->file != nullptr, path, ": cannot open for writing");
  const std::vector<uint8_t> vlr = impl_->WktVlr();
  impl_->point_offset =
      static_cast<uint32_t>((options.version_minor == 4 ? kHeader14Size : kLegacyHeaderSize) +
                            vlr.size());
  const std::vector<uint8_t> header = impl_->Header();
  std::fwrite(header.data(), 1, header.size(), impl_->file);
  if (!vlr.empty()) std::fwrite(vlr.data(), 1, vlr.size(), impl_->file);  // data() may be null
}

LasWriter::~LasWriter() {
  if (impl_->file) std::fclose(impl_->file);
}

void LasWriter::Write(const PointChunk& pts) {
  Impl& w = *impl_;
  DIMKIT_CHECK(!w.closed);
  const size_t n = pts.Size();
  if (n == 0) return;
  if (!w.options.has_offset) {
    w.options.offset = {std::floor(pts.x[0] / 1000) * 1000, std::floor(pts.y[0] / 1000) * 1000,
                        std::floor(pts.z[0] / 1000) * 1000};
    w.options.has_offset = true;
  }
  if (w.count == 0) {
    w.min = {pts.x[0], pts.y[0], pts.z[0]};
    w.max = w.min;
  }
  const size_t rec = w.RecordLength();
  w.buffer.assign(n * rec, 0);
  const bool v14 = w.options.version_minor == 4;
  const auto& s = w.options.scale;
  const auto& o = w.options.offset;
  for (size_t i = 0; i < n; ++i) {
    uint8_t* p = w.buffer.data() + i * rec;
    const double c[3] = {pts.x[i], pts.y[i], pts.z[i]};
    for (int k = 0; k < 3; ++k) {
      const double r = std::round((c[k] - o[k]) / s[k]);
      DIMKIT_REQUIRE(r >= std::numeric_limits<int32_t>::min() &&
                         r <= std::numeric_limits<int32_t>::max(),
                     w.path, ": coordinate ", c[k], " does not fit LAS int32 records with scale ",
                     s[k], " and offset ", o[k]);
      const int32_t ri = static_cast<int32_t>(r);
      std::memcpy(p + 4 * k, &ri, 4);
      // Bounds of the stored (quantised) values, as readers will see them.
      const double stored = ri * s[k] + o[k];
      w.min[k] = std::min(w.min[k], stored);
      w.max[k] = std::max(w.max[k], stored);
    }
    std::memcpy(p + 12, &pts.intensity[i], 2);
    const uint8_t ret = pts.return_number[i], nret = pts.number_of_returns[i];
    if (v14) {
      p[14] = static_cast<uint8_t>((ret & 0x0F) | ((nret & 0x0F) << 4));
      p[16] = pts.classification[i];
    } else {
      p[14] = static_cast<uint8_t>((ret & 0x07) | ((nret & 0x07) << 3));
      p[15] = pts.classification[i] & 0x1F;
    }
    if (ret >= 1 && ret <= (v14 ? 15 : 5)) ++w.by_return[ret - 1];
  }
  const size_t put = std::fwrite(w.buffer.data(), 1, w.buffer.size(), w.file);
  if (put != w.buffer.size()) throw Error(StrCat(w.path, ": write failed (disk full?)"));
  w.count += n;
}

void LasWriter::Close() {
  Impl& w = *impl_;
  DIMKIT_CHECK(!w.closed);
  const std::vector<uint8_t> header = w.Header();
  std::fseek(w.file, 0, SEEK_SET);
  std::fwrite(header.data(), 1, header.size(), w.file);
  const bool ok = std::fflush(w.file) == 0;
  std::fclose(w.file);
  w.file = nullptr;
  if (!ok) throw Error(StrCat(w.path, ": write failed"));
  w.out->Commit();
  w.closed = true;
}

void WriteLas(const std::string& path, const PointCloud& cloud, const LasWriterOptions& options) {
  LasWriter writer(path, options);
  writer.Write(cloud);
  writer.Close();
}

}  // namespace dimkit::io
