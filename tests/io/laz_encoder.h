// A test-only LAZ encoder: LASzip's arithmetic encoder (FastAC, as LASzip's ArithmeticEncoder
// writes it), its integer compressor, the POINT10 v2 item and the chunk table, written from
// LASzip's encoder side so that a fresh clone can test the decoder on files made here (PDAL's
// LAZ files in ../shared test it against real writers). The adaptive models are the decoder's
// own (io/laz/decoder.h): both sides must update them identically, which is what is tested.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "io/laz/decoder.h"
#include "io/laz/predictors.h"
#include "io/little_endian.h"

namespace dimkit::io::laz::testing {

class Encoder {
 public:
  void EncodeBit(BitModel* m, uint32_t bit) {
    const uint32_t x = m->bit_0_prob_ * (length_ >> kBitLengthShift);
    if (bit == 0) {
      length_ = x;
      ++m->bit_0_count_;
    } else {
      Add(x);
      length_ -= x;
    }
    if (length_ < kMinLength) Renormalise();
    if (--m->bits_until_update_ == 0) m->Update();
  }
  void EncodeSymbol(SymbolModel* m, uint32_t sym) {
    uint32_t x;
    if (sym == m->symbols_ - 1) {
      x = m->distribution_[sym] * (length_ >> kLengthShift);
      Add(x);
      length_ -= x;
    } else {
      x = m->distribution_[sym] * (length_ >>= kLengthShift);
      Add(x);
      length_ = m->distribution_[sym + 1] * length_ - x;
    }
    if (length_ < kMinLength) Renormalise();
    ++m->count_[sym];
    if (--m->symbols_until_update_ == 0) m->Update();
  }
  void WriteBits(uint32_t bits, uint32_t sym) {
    if (bits > 19) {
      WriteShort(sym & 0xFFFF);
      sym >>= 16;
      bits -= 16;
    }
    Add(sym * (length_ >>= bits));
    if (length_ < kMinLength) Renormalise();
  }
  void WriteShort(uint32_t sym) {
    Add(sym * (length_ >>= 16));
    if (length_ < kMinLength) Renormalise();
  }
  // The stream's bytes, flushed as LASzip's done() flushes them.
  std::vector<uint8_t> Finish() {
    bool another_byte = true;
    if (length_ > 2 * kMinLength) {
      Add(kMinLength);
      length_ = kMinLength >> 1;
    } else {
      Add(kMinLength >> 1);
      length_ = kMinLength >> 9;
      another_byte = false;
    }
    Renormalise();
    out_.push_back(0);
    out_.push_back(0);
    if (another_byte) out_.push_back(0);
    return out_;
  }

 private:
  void Add(uint32_t x) {
    const uint32_t before = base_;
    base_ += x;
    if (before > base_) {  // carry into the bytes already written
      size_t i = out_.size();
      while (out_[--i] == 0xFF) out_[i] = 0;
      ++out_[i];
    }
  }
  void Renormalise() {
    do {
      out_.push_back(uint8_t(base_ >> 24));
      base_ <<= 8;
    } while ((length_ <<= 8) < kMinLength);
  }
  uint32_t base_ = 0, length_ = kMaxLength;
  std::vector<uint8_t> out_;
};

// LASzip's IntegerCompressor, the mirror of IntegerDecoder.
class IntegerCompressor {
 public:
  explicit IntegerCompressor(uint32_t bits, uint32_t contexts = 1, uint32_t bits_high = 8)
      : bits_high_(bits_high), corr_bits_(bits && bits < 32 ? bits : 32) {
    if (corr_bits_ < 32) {
      corr_range_ = 1u << corr_bits_;
      corr_min_ = -int32_t(corr_range_ / 2);
      corr_max_ = int32_t(corr_min_ + corr_range_ - 1);
    }
    for (uint32_t i = 0; i < contexts; ++i) bits_.emplace_back(corr_bits_ + 1);
    for (uint32_t i = 1; i <= corr_bits_; ++i) corrector_.emplace_back(i <= bits_high_ ? 1u << i : 1u << bits_high_);
    for (SymbolModel& m : bits_) m.Init();
    bit_.Init();
    for (SymbolModel& m : corrector_) m.Init();
  }
  void Compress(Encoder* e, int32_t pred, int32_t real, uint32_t context = 0) {
    int32_t corr = int32_t(uint32_t(real) - uint32_t(pred));
    if (corr_range_) {
      if (corr < corr_min_) corr += int32_t(corr_range_);
      else if (corr > corr_max_) corr -= int32_t(corr_range_);
    }
    WriteCorrector(e, corr, &bits_[context]);
  }
  uint32_t K() const { return k_; }

 private:
  void WriteCorrector(Encoder* e, int32_t c, SymbolModel* m) {
    uint32_t c1 = c <= 0 ? uint32_t(-int64_t(c)) : uint32_t(c - 1);
    k_ = 0;
    while (c1) c1 >>= 1, ++k_;
    e->EncodeSymbol(m, k_);
    if (k_ == 0) {
      e->EncodeBit(&bit_, uint32_t(c));
      return;
    }
    if (k_ >= 32) return;
    uint32_t v = c < 0 ? uint32_t(int64_t(c) + (int64_t(1) << k_) - 1) : uint32_t(c - 1);
    if (k_ <= bits_high_) {
      e->EncodeSymbol(&corrector_[k_ - 1], v);
    } else {
      const uint32_t k1 = k_ - bits_high_;
      e->EncodeSymbol(&corrector_[k_ - 1], v >> k1);
      e->WriteBits(k1, v & ((1u << k1) - 1));
    }
  }
  uint32_t bits_high_, corr_bits_, corr_range_ = 0, k_ = 0;
  int32_t corr_min_ = 0, corr_max_ = 0;
  std::vector<SymbolModel> bits_, corrector_;
  BitModel bit_;
};

// POINT10 v2, encoding side (LASzip's LASwritePoint10v2).
class Point10Encoder {
 public:
  explicit Point10Encoder(const uint8_t* first) {
    scan_angle_[0] = std::make_unique<SymbolModel>(256);
    scan_angle_[1] = std::make_unique<SymbolModel>(256);
    scan_angle_[0]->Init();
    scan_angle_[1]->Init();
    changed_.Init();
    for (int i = 0; i < 16; ++i) {
      last_dx_[i].Init();
      last_dy_[i].Init();
      last_intensity_[i] = 0;
      last_height_[i / 2] = 0;
    }
    std::memcpy(last_, first, 20);
    last_[12] = last_[13] = 0;
  }
  void Write(Encoder* e, const uint8_t* item) {
    const uint32_t r = item[14] & 7, n = (item[14] >> 3) & 7, m = kReturnMap[n][r], l = ReturnLevel(n, r);
    const uint16_t intensity = GetLe<uint16_t>(item + 12);
    const uint32_t changed = (uint32_t(item[14] != last_[14]) << 5) | (uint32_t(intensity != last_intensity_[m]) << 4) |
                             (uint32_t(item[15] != last_[15]) << 3) | (uint32_t(item[16] != last_[16]) << 2) |
                             (uint32_t(item[17] != last_[17]) << 1) |
                             uint32_t(GetLe<uint16_t>(item + 18) != GetLe<uint16_t>(last_ + 18));
    e->EncodeSymbol(&changed_, changed);
    if (changed & 32) e->EncodeSymbol(Model(&bit_byte_, last_[14]), item[14]);
    if (changed & 16) {
      ic_intensity_.Compress(e, last_intensity_[m], intensity, m < 3 ? m : 3);
      last_intensity_[m] = intensity;
    }
    if (changed & 8) e->EncodeSymbol(Model(&classification_, last_[15]), item[15]);
    if (changed & 4) e->EncodeSymbol(scan_angle_[(item[14] >> 6) & 1].get(), Fold(int32_t(item[16]) - last_[16]));
    if (changed & 2) e->EncodeSymbol(Model(&user_data_, last_[17]), item[17]);
    if (changed & 1) ic_point_source_.Compress(e, GetLe<uint16_t>(last_ + 18), GetLe<uint16_t>(item + 18));
    const int32_t dx = int32_t(uint32_t(GetLe<int32_t>(item)) - uint32_t(GetLe<int32_t>(last_)));
    ic_dx_.Compress(e, last_dx_[m].Get(), dx, n == 1);
    last_dx_[m].Add(dx);
    uint32_t kb = ic_dx_.K();
    const int32_t dy = int32_t(uint32_t(GetLe<int32_t>(item + 4)) - uint32_t(GetLe<int32_t>(last_ + 4)));
    ic_dy_.Compress(e, last_dy_[m].Get(), dy, (n == 1) + (kb < 20 ? kb & ~1u : 20));
    last_dy_[m].Add(dy);
    kb = (ic_dx_.K() + ic_dy_.K()) / 2;
    const int32_t z = GetLe<int32_t>(item + 8);
    ic_z_.Compress(e, last_height_[l], z, (n == 1) + (kb < 18 ? kb & ~1u : 18));
    last_height_[l] = z;
    std::memcpy(last_, item, 20);
  }

 private:
  using Table = std::unique_ptr<SymbolModel>[256];
  static SymbolModel* Model(Table* t, uint8_t key) { return LazyModel(&(*t)[key], 256); }
  uint8_t last_[20];
  uint16_t last_intensity_[16];
  int32_t last_height_[8];
  Median5 last_dx_[16], last_dy_[16];
  SymbolModel changed_{64};
  IntegerCompressor ic_intensity_{16, 4}, ic_point_source_{16}, ic_dx_{32, 2}, ic_dy_{32, 22}, ic_z_{32, 20};
  std::unique_ptr<SymbolModel> scan_angle_[2];
  Table bit_byte_, classification_, user_data_;
};

// One chunk of POINT10 v2 records (20 bytes each): the first raw, the rest coded.
inline std::vector<uint8_t> EncodePoint10Chunk(const uint8_t* records, size_t count) {
  std::vector<uint8_t> out(records, records + 20);
  if (count == 1) return out;
  Encoder e;
  Point10Encoder p(records);
  for (size_t i = 1; i < count; ++i) p.Write(&e, records + 20 * i);
  const std::vector<uint8_t> coded = e.Finish();
  out.insert(out.end(), coded.begin(), coded.end());
  return out;
}

// The chunk table: version 0, the count, each entry coded against the one before (points in
// context 0 when `points` is given, bytes in context 1).
inline std::vector<uint8_t> EncodeChunkTable(const std::vector<uint32_t>& bytes, const std::vector<uint32_t>* points) {
  std::vector<uint8_t> out(8);
  PutLe<uint32_t>(out.data(), 0);
  PutLe<uint32_t>(out.data() + 4, uint32_t(bytes.size()));
  Encoder e;
  IntegerCompressor ic(32, 2);
  int32_t prev_points = 0, prev_bytes = 0;
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (points) {
      ic.Compress(&e, prev_points, int32_t((*points)[i]), 0);
      prev_points = int32_t((*points)[i]);
    }
    ic.Compress(&e, prev_bytes, int32_t(bytes[i]), 1);
    prev_bytes = int32_t(bytes[i]);
  }
  const std::vector<uint8_t> coded = e.Finish();
  out.insert(out.end(), coded.begin(), coded.end());
  return out;
}

// A whole LAZ file of point format 0 (compressor 2, fixed chunks): LAS 1.2 header with the
// compression bit, the laszip VLR, the chunk table offset, the chunks, the table.
inline std::vector<uint8_t> EncodeLazFormat0(const std::vector<uint8_t>& records, uint32_t chunk_size,
                                             const std::vector<uint8_t>& header_227) {
  const size_t n = records.size() / 20;
  std::vector<uint8_t> vlr(54 + 34 + 6, 0);
  std::memcpy(vlr.data() + 2, "laszip encoded", 14);
  PutLe<uint16_t>(vlr.data() + 18, 22204);
  PutLe<uint16_t>(vlr.data() + 20, 34 + 6);
  uint8_t* p = vlr.data() + 54;
  PutLe<uint16_t>(p, 2);       // compressor: point-wise chunked
  PutLe<uint16_t>(p + 2, 0);   // coder: arithmetic
  p[4] = 2;                    // LASzip 2.2
  p[5] = 2;
  PutLe<uint32_t>(p + 12, chunk_size);
  PutLe<int64_t>(p + 16, -1);  // no special EVLRs
  PutLe<int64_t>(p + 24, -1);
  PutLe<uint16_t>(p + 32, 1);
  PutLe<uint16_t>(p + 34, 6);  // POINT10
  PutLe<uint16_t>(p + 36, 20);
  PutLe<uint16_t>(p + 38, 2);  // version 2
  std::vector<uint8_t> file = header_227;
  file[104] |= 0x80;           // compressed
  PutLe<uint32_t>(file.data() + 96, uint32_t(227 + vlr.size()));
  PutLe<uint32_t>(file.data() + 100, 1);
  file.insert(file.end(), vlr.begin(), vlr.end());
  const size_t table_at = file.size();
  file.resize(file.size() + 8);
  std::vector<uint32_t> sizes;
  for (size_t first = 0; first < n; first += chunk_size) {
    const size_t count = std::min<size_t>(chunk_size, n - first);
    const std::vector<uint8_t> c = EncodePoint10Chunk(records.data() + 20 * first, count);
    sizes.push_back(uint32_t(c.size()));
    file.insert(file.end(), c.begin(), c.end());
  }
  PutLe<int64_t>(file.data() + table_at, int64_t(file.size()));
  const std::vector<uint8_t> table = EncodeChunkTable(sizes, nullptr);
  file.insert(file.end(), table.begin(), table.end());
  return file;
}

}  // namespace dimkit::io::laz::testing
