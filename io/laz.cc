#include "io/laz.h"

#include <algorithm>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "io/little_endian.h"

namespace dimkit::io {
namespace {


// Item types of the LASzip VLR.
enum ItemType : uint16_t { kByte = 0, kPoint10 = 6, kGpsTime11 = 7, kRgb12 = 8, kPoint14 = 10, kRgb14 = 11,
                           kRgbNir14 = 12, kWavePacket14 = 13, kByte14 = 14, kWavePacket13 = 9 };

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

// ---- The arithmetic decoder --------------------------------------------------------------
// Interval length and value in 32 bits; renormalised a byte at a time below 2^24. Models adapt
// their counts and rebuild their distribution periodically, exactly as the encoder did, so that
// both sides stay in step.
constexpr uint32_t kMinLength = 0x01000000u, kMaxLength = 0xFFFFFFFFu;
constexpr int kBitLengthShift = 13, kBitMaxCount = 1 << kBitLengthShift;
constexpr int kLengthShift = 15, kMaxCount = 1 << kLengthShift;

class ByteSource {
 public:
  ByteSource(const uint8_t* data, size_t size, const std::string* name) : p_(data), end_(data + size), name_(name) {}
  uint8_t Next() {
    if (p_ < end_) return *p_++;
    // The decoder looks a few bytes ahead of what the last symbol needs; beyond that the chunk
    // is shorter than its points.
    DIMKIT_REQUIRE(++overrun_ <= 4, *name_, ": LAZ chunk ends early (truncated or corrupt compressed data)");
    return 0;
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
  const std::string* name_;
  int overrun_ = 0;
};

class BitModel {
 public:
  void Init() {
    bit_0_count_ = 1;
    bit_count_ = 2;
    bit_0_prob_ = 1u << (kBitLengthShift - 1);
    update_cycle_ = bits_until_update_ = 4;
  }
  uint32_t bit_0_prob_;
  uint32_t bit_0_count_, bit_count_, update_cycle_, bits_until_update_;
  void Update() {
    if ((bit_count_ += update_cycle_) > uint32_t(kBitMaxCount)) {
      bit_count_ = (bit_count_ + 1) >> 1;
      bit_0_count_ = (bit_0_count_ + 1) >> 1;
      if (bit_0_count_ == bit_count_) ++bit_count_;
    }
    const uint32_t scale = 0x80000000u / bit_count_;
    bit_0_prob_ = (bit_0_count_ * scale) >> (31 - kBitLengthShift);
    update_cycle_ = (5 * update_cycle_) >> 2;
    if (update_cycle_ > 64) update_cycle_ = 64;
    bits_until_update_ = update_cycle_;
  }
};

class SymbolModel {
 public:
  // Large alphabets keep a lookup table from the top bits of a scaled value to the range of
  // symbols it can be (FastAC's decoder table): a few comparisons instead of a bisection.
  explicit SymbolModel(uint32_t symbols) : symbols_(symbols), distribution_(symbols), count_(symbols) {
    if (symbols_ > 16) {
      uint32_t table_bits = 3;
      while (symbols_ > (1u << (table_bits + 2))) ++table_bits;
      table_size_ = 1u << table_bits;
      table_shift_ = kLengthShift - table_bits;
      table_.assign(table_size_ + 2, 0);
    }
  }
  void Init() {
    std::fill(count_.begin(), count_.end(), 1u);
    total_ = 0;
    update_cycle_ = symbols_;
    Update();
    symbols_until_update_ = update_cycle_ = (symbols_ + 6) >> 1;
  }
  void Update() {
    if ((total_ += update_cycle_) > uint32_t(kMaxCount)) {
      total_ = 0;
      for (uint32_t& c : count_) total_ += (c = (c + 1) >> 1);
    }
    uint32_t sum = 0, s = 0;
    const uint32_t scale = 0x80000000u / total_;
    for (uint32_t k = 0; k < symbols_; ++k) {
      distribution_[k] = (scale * sum) >> (31 - kLengthShift);
      sum += count_[k];
      if (table_size_) {
        const uint32_t w = distribution_[k] >> table_shift_;
        while (s < w) table_[++s] = k - 1;
      }
    }
    if (table_size_) {
      table_[0] = 0;
      while (s <= table_size_) table_[++s] = symbols_ - 1;
    }
    update_cycle_ = (5 * update_cycle_) >> 2;
    const uint32_t max_cycle = (symbols_ + 6) << 3;
    if (update_cycle_ > max_cycle) update_cycle_ = max_cycle;
    symbols_until_update_ = update_cycle_;
  }
  uint32_t symbols_;
  std::vector<uint32_t> distribution_, count_, table_;
  uint32_t table_size_ = 0, table_shift_ = 0;
  uint32_t total_ = 0, update_cycle_ = 0, symbols_until_update_ = 0;
};

// Models made on first use (contexts that most files never reach), initialised then.
SymbolModel* LazyModel(std::unique_ptr<SymbolModel>* slot, uint32_t symbols) {
  if (!*slot) {
    *slot = std::make_unique<SymbolModel>(symbols);
    (*slot)->Init();
  }
  return slot->get();
}

class Decoder {
 public:
  Decoder(const uint8_t* data, size_t size, const std::string* name) : in_(data, size, name) {
    length_ = kMaxLength;
    value_ = uint32_t(in_.Next()) << 24;
    value_ |= uint32_t(in_.Next()) << 16;
    value_ |= uint32_t(in_.Next()) << 8;
    value_ |= uint32_t(in_.Next());
  }
  uint32_t DecodeBit(BitModel* m) {
    const uint32_t x = m->bit_0_prob_ * (length_ >> kBitLengthShift);
    const uint32_t sym = value_ >= x;
    if (sym == 0) {
      length_ = x;
      ++m->bit_0_count_;
    } else {
      value_ -= x;
      length_ -= x;
    }
    if (length_ < kMinLength) Renormalise();
    if (--m->bits_until_update_ == 0) m->Update();
    return sym;
  }
  // The symbol whose cumulative range holds the value: through the lookup table for large
  // alphabets, by bisection for small ones (the same decision either way).
  uint32_t DecodeSymbol(SymbolModel* m) {
    uint32_t n = m->symbols_, sym = 0, x = 0, y = length_;
    if (m->table_size_) {
      const uint32_t dv = value_ / (length_ >>= kLengthShift);
      const uint32_t t = dv >> m->table_shift_;
      sym = m->table_[t];
      n = m->table_[t + 1] + 1;
      while (n > sym + 1) {
        const uint32_t k = (sym + n) >> 1;
        if (m->distribution_[k] > dv) n = k;
        else sym = k;
      }
      x = m->distribution_[sym] * length_;
      if (sym != m->symbols_ - 1) y = m->distribution_[sym + 1] * length_;
      return Finish(m, sym, x, y);
    }
    length_ >>= kLengthShift;
    uint32_t k = n >> 1;
    do {
      const uint32_t z = length_ * m->distribution_[k];
      if (z > value_) {
        n = k;
        y = z;
      } else {
        sym = k;
        x = z;
      }
    } while ((k = (sym + n) >> 1) != sym);
    return Finish(m, sym, x, y);
  }
  uint32_t Finish(SymbolModel* m, uint32_t sym, uint32_t x, uint32_t y) {
    value_ -= x;
    length_ = y - x;
    if (length_ < kMinLength) Renormalise();
    ++m->count_[sym];
    if (--m->symbols_until_update_ == 0) m->Update();
    return sym;
  }
  uint32_t ReadBits(uint32_t bits) {
    if (bits > 19) {
      const uint32_t low = ReadShort();
      return (ReadBits(bits - 16) << 16) | low;
    }
    const uint32_t sym = value_ / (length_ >>= bits);
    value_ -= length_ * sym;
    if (length_ < kMinLength) Renormalise();
    return sym;
  }
  uint32_t ReadShort() {
    const uint32_t sym = value_ / (length_ >>= 16);
    value_ -= length_ * sym;
    if (length_ < kMinLength) Renormalise();
    return sym;
  }
  uint32_t ReadInt() {
    const uint32_t low = ReadShort();
    return (ReadShort() << 16) | low;
  }
  uint64_t ReadInt64() {
    const uint64_t low = ReadInt();
    return (uint64_t(ReadInt()) << 32) | low;
  }

 private:
  void Renormalise() {
    do {
      value_ = (value_ << 8) | in_.Next();
    } while ((length_ <<= 8) < kMinLength);
  }
  ByteSource in_;
  uint32_t value_, length_;
};

// Integers as corrections to a prediction: the correction's bit length k (one model per
// context), then its value within [-(2^k - 1), 2^k] (one model per k, the low bits raw when
// k exceeds bits_high).
class IntegerDecoder {
 public:
  explicit IntegerDecoder(uint32_t bits, uint32_t contexts = 1, uint32_t bits_high = 8, uint32_t range = 0)
      : bits_high_(bits_high) {
    if (range) {
      corr_bits_ = 0;
      corr_range_ = range;
      while (range) range >>= 1, ++corr_bits_;
      if (corr_range_ == (1u << (corr_bits_ - 1))) --corr_bits_;
    } else if (bits && bits < 32) {
      corr_bits_ = bits;
      corr_range_ = 1u << bits;
    } else {
      corr_bits_ = 32;
      corr_range_ = 0;
    }
    for (uint32_t i = 0; i < contexts; ++i) bits_.emplace_back(corr_bits_ + 1);
    for (uint32_t i = 1; i <= corr_bits_; ++i) corrector_.emplace_back(i <= bits_high_ ? 1u << i : 1u << bits_high_);
  }
  void Init() {
    for (SymbolModel& m : bits_) m.Init();
    bit_.Init();
    for (SymbolModel& m : corrector_) m.Init();
  }
  int32_t Decompress(Decoder* d, int32_t pred, uint32_t context = 0) {
    int32_t real = int32_t(uint32_t(pred) + uint32_t(ReadCorrector(d, &bits_[context])));
    if (corr_range_) {
      if (real < 0) real += int32_t(corr_range_);
      else if (uint32_t(real) >= corr_range_) real -= int32_t(corr_range_);
    }
    return real;
  }
  uint32_t K() const { return k_; }

 private:
  int32_t ReadCorrector(Decoder* d, SymbolModel* m) {
    k_ = d->DecodeSymbol(m);
    if (k_ == 0) return int32_t(d->DecodeBit(&bit_));
    // c in [0, 2^k), from one model (k <= bits_high) or a model for the high bits and k1 raw
    // low bits; then mapped back to [-(2^k - 1), -(2^(k-1))] or [2^(k-1) + 1, 2^k].
    int64_t c;
    if (k_ <= bits_high_) {
      c = d->DecodeSymbol(&corrector_[k_ - 1]);
    } else {
      const uint32_t k1 = k_ - bits_high_;
      c = d->DecodeSymbol(&corrector_[k_ - 1]);
      c = (c << k1) | d->ReadBits(k1);
    }
    if (c >= (int64_t(1) << (k_ - 1))) c += 1;
    else c -= (int64_t(1) << k_) - 1;
    return int32_t(uint32_t(uint64_t(c)));
  }
  uint32_t bits_high_, corr_bits_ = 0, corr_range_ = 0, k_ = 0;
  std::vector<SymbolModel> bits_, corrector_;
  BitModel bit_;
};

// Streaming median of the last five values (LASzip's predictor of x and y steps).
class Median5 {
 public:
  void Init() {
    std::fill(v_, v_ + 5, 0);
    high_ = true;
  }
  int32_t Get() const { return v_[2]; }
  void Add(int32_t x) {
    if (high_) {
      if (x < v_[2]) {
        v_[4] = v_[3];
        v_[3] = v_[2];
        if (x < v_[0]) v_[2] = v_[1], v_[1] = v_[0], v_[0] = x;
        else if (x < v_[1]) v_[2] = v_[1], v_[1] = x;
        else v_[2] = x;
      } else {
        if (x < v_[3]) v_[4] = v_[3], v_[3] = x;
        else v_[4] = x;
        high_ = false;
      }
    } else {
      if (v_[2] < x) {
        v_[0] = v_[1];
        v_[1] = v_[2];
        if (v_[4] < x) v_[2] = v_[3], v_[3] = v_[4], v_[4] = x;
        else if (v_[3] < x) v_[2] = v_[3], v_[3] = x;
        else v_[2] = x;
      } else {
        if (v_[1] < x) v_[0] = v_[1], v_[1] = x;
        else v_[0] = x;
        high_ = true;
      }
    }
  }

 private:
  int32_t v_[5];
  bool high_ = true;
};

// Context of a point's return number r and count n (LASzip's tables, which also give contexts
// to the "impossible" combinations some files hold).
constexpr uint8_t kReturnMap[8][8] = {{15, 14, 13, 12, 11, 10, 9, 8}, {14, 0, 1, 3, 6, 10, 10, 9},
                                      {13, 1, 2, 4, 7, 11, 11, 10},   {12, 3, 4, 5, 8, 12, 12, 11},
                                      {11, 6, 7, 8, 9, 13, 13, 12},   {10, 10, 11, 12, 13, 14, 14, 13},
                                      {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
inline uint32_t ReturnLevel(uint32_t n, uint32_t r) { return n > r ? n - r : r - n; }

inline uint8_t Fold(int32_t v) { return uint8_t(v & 0xFF); }
inline int32_t Clamp8(int32_t v) { return v < 0 ? 0 : v > 255 ? 255 : v; }

class ItemDecoder {
 public:
  virtual ~ItemDecoder() = default;
  virtual void Init(const uint8_t* item) = 0;
  virtual void Read(Decoder* d, uint8_t* item) = 0;
};

class Point10 : public ItemDecoder {
 public:
  Point10() : ic_intensity_(16, 4), ic_point_source_(16), ic_dx_(32, 2), ic_dy_(32, 22), ic_z_(32, 20) {
    scan_angle_[0] = std::make_unique<SymbolModel>(256);
    scan_angle_[1] = std::make_unique<SymbolModel>(256);
  }
  void Init(const uint8_t* item) override {
    for (int i = 0; i < 16; ++i) {
      last_dx_[i].Init();
      last_dy_[i].Init();
      last_intensity_[i] = 0;
      last_height_[i / 2] = 0;
    }
    changed_.Init();
    ic_intensity_.Init();
    scan_angle_[0]->Init();
    scan_angle_[1]->Init();
    ic_point_source_.Init();
    for (auto* table : {&bit_byte_, &classification_, &user_data_})
      for (auto& m : *table)
        if (m) m->Init();
    ic_dx_.Init();
    ic_dy_.Init();
    ic_z_.Init();
    std::memcpy(last_, item, 20);
    last_[12] = last_[13] = 0;  // the intensity is predicted from zero
  }
  void Read(Decoder* d, uint8_t* item) override {
    const uint32_t changed = d->DecodeSymbol(&changed_);
    uint32_t r, n, m, l;
    auto returns = [&] {
      r = last_[14] & 7;
      n = (last_[14] >> 3) & 7;
      m = kReturnMap[n][r];
      l = ReturnLevel(n, r);
    };
    if (changed) {
      if (changed & 32) last_[14] = uint8_t(d->DecodeSymbol(Model(&bit_byte_, last_[14])));
      returns();
      if (changed & 16) {
        const uint16_t v = uint16_t(ic_intensity_.Decompress(d, last_intensity_[m], m < 3 ? m : 3));
        PutLe<uint16_t>(last_ + 12, v);
        last_intensity_[m] = v;
      } else {
        PutLe<uint16_t>(last_ + 12, last_intensity_[m]);
      }
      if (changed & 8) last_[15] = uint8_t(d->DecodeSymbol(Model(&classification_, last_[15])));
      if (changed & 4) {
        const int32_t v = int32_t(d->DecodeSymbol(scan_angle_[(last_[14] >> 6) & 1].get()));
        last_[16] = Fold(v + last_[16]);
      }
      if (changed & 2) last_[17] = uint8_t(d->DecodeSymbol(Model(&user_data_, last_[17])));
      if (changed & 1) PutLe<uint16_t>(last_ + 18, uint16_t(ic_point_source_.Decompress(d, GetLe<uint16_t>(last_ + 18))));
    } else {
      returns();
    }
    // x, y: steps predicted by the median of the last steps of points with the same return
    // context; z: the last height of the same return level. The contexts grow with the bit
    // length of the preceding corrections.
    int32_t diff = ic_dx_.Decompress(d, last_dx_[m].Get(), n == 1);
    PutLe<int32_t>(last_, int32_t(uint32_t(GetLe<int32_t>(last_)) + uint32_t(diff)));
    last_dx_[m].Add(diff);
    uint32_t kb = ic_dx_.K();
    diff = ic_dy_.Decompress(d, last_dy_[m].Get(), (n == 1) + (kb < 20 ? kb & ~1u : 20));
    PutLe<int32_t>(last_ + 4, int32_t(uint32_t(GetLe<int32_t>(last_ + 4)) + uint32_t(diff)));
    last_dy_[m].Add(diff);
    kb = (ic_dx_.K() + ic_dy_.K()) / 2;
    const int32_t z = ic_z_.Decompress(d, last_height_[l], (n == 1) + (kb < 18 ? kb & ~1u : 18));
    PutLe<int32_t>(last_ + 8, z);
    last_height_[l] = z;
    std::memcpy(item, last_, 20);
  }

 private:
  using Table = std::unique_ptr<SymbolModel>[256];
  static SymbolModel* Model(Table* t, uint8_t key) { return LazyModel(&(*t)[key], 256); }
  uint8_t last_[20];
  uint16_t last_intensity_[16];
  int32_t last_height_[8];
  Median5 last_dx_[16], last_dy_[16];
  SymbolModel changed_{64};
  IntegerDecoder ic_intensity_, ic_point_source_, ic_dx_, ic_dy_, ic_z_;
  std::unique_ptr<SymbolModel> scan_angle_[2];
  Table bit_byte_, classification_, user_data_;
};

// GPS times as integer steps of the last difference (a multiple, or a small negative one), in up
// to four interleaved sequences (several scanners, or returns out of order): LASzip's GPSTIME11
// v2 coding, which the layered POINT14 v3 keeps with its codes renumbered: no "unchanged" code
// (the point layer says whether the time changed), so every v3 code is the v2 code less one
// (below the full-time code of the multiplier alphabet, the codes agree).
class GpsSequences {
  static constexpr int kMulti = 500, kMultiMinus = -10;
  static constexpr int kUnchanged = kMulti - kMultiMinus + 1, kCodeFull = kMulti - kMultiMinus + 2;

 public:
  explicit GpsSequences(bool layered)
      : layered_(layered), multi_(layered ? kCodeFull + 3 : kCodeFull + 4), zero_diff_(layered ? 5 : 6), ic_(32, 9) {}
  void Init(int64_t first) {
    last_ = next_ = 0;
    std::fill(diff_, diff_ + 4, 0);
    std::fill(extreme_, extreme_ + 4, 0);
    multi_.Init();
    zero_diff_.Init();
    ic_.Init();
    time_[0] = first;
    time_[1] = time_[2] = time_[3] = 0;
  }
  // The next time (the double's bits).
  int64_t Read(Decoder* d) {
    for (;;) {
      if (diff_[last_] == 0) {
        const int32_t multi = int32_t(d->DecodeSymbol(&zero_diff_)) + (layered_ ? 1 : 0);
        if (multi == 1) {
          diff_[last_] = ic_.Decompress(d, 0, 0);
          time_[last_] += diff_[last_];
          extreme_[last_] = 0;
        } else if (multi == 2) {
          FullTime(d);
        } else if (multi > 2) {
          last_ = (last_ + multi - 2) & 3;
          continue;
        }
        return time_[last_];
      }
      int32_t multi = int32_t(d->DecodeSymbol(&multi_));
      if (layered_ && multi >= kUnchanged) ++multi;
      if (multi == 1) {
        time_[last_] += ic_.Decompress(d, diff_[last_], 1);
        extreme_[last_] = 0;
      } else if (multi < kUnchanged) {
        auto scaled = [&](int32_t f) { return int32_t(uint32_t(f) * uint32_t(diff_[last_])); };
        int32_t diff;
        if (multi == 0) {
          diff = ic_.Decompress(d, 0, 7);
          if (++extreme_[last_] > 3) diff_[last_] = diff, extreme_[last_] = 0;
        } else if (multi < kMulti) {
          diff = ic_.Decompress(d, scaled(multi), multi < 10 ? 2 : 3);
        } else if (multi == kMulti) {
          diff = ic_.Decompress(d, scaled(kMulti), 4);
          if (++extreme_[last_] > 3) diff_[last_] = diff, extreme_[last_] = 0;
        } else {
          multi = kMulti - multi;
          if (multi > kMultiMinus) {
            diff = ic_.Decompress(d, scaled(multi), 5);
          } else {
            diff = ic_.Decompress(d, scaled(kMultiMinus), 6);
            if (++extreme_[last_] > 3) diff_[last_] = diff, extreme_[last_] = 0;
          }
        }
        time_[last_] += diff;
      } else if (multi == kCodeFull) {
        FullTime(d);
      } else if (multi > kCodeFull) {
        last_ = (last_ + multi - kCodeFull) & 3;
        continue;
      }
      return time_[last_];
    }
  }

 private:
  void FullTime(Decoder* d) {
    next_ = (next_ + 1) & 3;
    const uint64_t high = uint32_t(ic_.Decompress(d, int32_t(uint64_t(time_[last_]) >> 32), 8));
    time_[next_] = int64_t((high << 32) | d->ReadInt());
    last_ = next_;
    diff_[last_] = 0;
    extreme_[last_] = 0;
  }
  bool layered_;
  SymbolModel multi_, zero_diff_;
  IntegerDecoder ic_;
  int64_t time_[4];
  int32_t diff_[4], extreme_[4];
  uint32_t last_ = 0, next_ = 0;
};

class GpsTime11 : public ItemDecoder {
 public:
  void Init(const uint8_t* item) override { gps_.Init(GetLe<int64_t>(item)); }
  void Read(Decoder* d, uint8_t* item) override { PutLe<int64_t>(item, gps_.Read(d)); }

 private:
  GpsSequences gps_{false};
};

struct RgbModels {
  SymbolModel used{128};
  std::unique_ptr<SymbolModel> diff[6];
  RgbModels() {
    used.Init();
    for (auto& m : diff) {
      m = std::make_unique<SymbolModel>(256);
      m->Init();
    }
  }
};

// Colour as LASzip 2 and 3 code it: each byte that changed as a correction of a prediction that
// follows red's change.
void DecodeRgb(Decoder* d, RgbModels* m, const uint16_t* last, uint16_t* c) {
  const uint32_t sym = d->DecodeSymbol(&m->used);
  auto corr = [&](int k) { return int32_t(d->DecodeSymbol(m->diff[k].get())); };
  c[0] = (sym & 1) ? uint16_t(Fold(corr(0) + (last[0] & 255))) : uint16_t(last[0] & 0xFF);
  if (sym & 2) c[0] |= uint16_t(Fold(corr(1) + (last[0] >> 8))) << 8;
  else c[0] |= last[0] & 0xFF00;
  if (!(sym & 64)) {
    c[1] = c[2] = c[0];
    return;
  }
  int32_t diff = (c[0] & 0xFF) - (last[0] & 0xFF);
  if (sym & 4) c[1] = Fold(corr(2) + Clamp8(diff + (last[1] & 255)));
  else c[1] = last[1] & 0xFF;
  if (sym & 16) {
    const int32_t k = corr(4);
    diff = (diff + ((c[1] & 0xFF) - (last[1] & 0xFF))) / 2;
    c[2] = Fold(k + Clamp8(diff + (last[2] & 255)));
  } else {
    c[2] = last[2] & 0xFF;
  }
  diff = (c[0] >> 8) - (last[0] >> 8);
  if (sym & 8) c[1] |= uint16_t(Fold(corr(3) + Clamp8(diff + (last[1] >> 8)))) << 8;
  else c[1] |= last[1] & 0xFF00;
  if (sym & 32) {
    const int32_t k = corr(5);
    diff = (diff + ((c[1] >> 8) - (last[1] >> 8))) / 2;
    c[2] |= uint16_t(Fold(k + Clamp8(diff + (last[2] >> 8)))) << 8;
  } else {
    c[2] |= last[2] & 0xFF00;
  }
}

class Rgb12 : public ItemDecoder {
 public:
  void Init(const uint8_t* item) override {
    models_ = std::make_unique<RgbModels>();
    std::memcpy(last_, item, 6);
  }
  void Read(Decoder* d, uint8_t* item) override {
    uint16_t c[3];
    DecodeRgb(d, models_.get(), last_, c);
    std::memcpy(item, c, 6);
    std::memcpy(last_, c, 6);
  }

 private:
  std::unique_ptr<RgbModels> models_;
  uint16_t last_[3];
};

class Bytes : public ItemDecoder {
 public:
  explicit Bytes(int n) : last_(n) {
    for (int i = 0; i < n; ++i) models_.push_back(std::make_unique<SymbolModel>(256));
  }
  void Init(const uint8_t* item) override {
    for (auto& m : models_) m->Init();
    std::memcpy(last_.data(), item, last_.size());
  }
  void Read(Decoder* d, uint8_t* item) override {
    for (size_t i = 0; i < last_.size(); ++i) item[i] = last_[i] = Fold(last_[i] + int32_t(d->DecodeSymbol(models_[i].get())));
  }

 private:
  std::vector<std::unique_ptr<SymbolModel>> models_;
  std::vector<uint8_t> last_;
};


// ---- Version 1 items (LASzip 1.0-1.x, 2011) -------------------------------------------------
// Simpler predictors than version 2: x and y steps by the median of the last three, z from the
// last point, every attribute after the coordinates, bytes and colours as wrapped 8-bit
// corrections.

class Point10V1 : public ItemDecoder {
 public:
  Point10V1() : ic_dx_(32), ic_dy_(32, 20), ic_z_(32, 20), ic_intensity_(16), ic_scan_angle_(8, 2), ic_point_source_(16) {}
  void Init(const uint8_t* item) override {
    std::fill(last_dx_, last_dx_ + 3, 0);
    std::fill(last_dy_, last_dy_ + 3, 0);
    incr_ = 0;
    for (IntegerDecoder* ic : {&ic_dx_, &ic_dy_, &ic_z_, &ic_intensity_, &ic_scan_angle_, &ic_point_source_}) ic->Init();
    changed_.Init();
    for (auto* table : {&bit_byte_, &classification_, &user_data_})
      for (auto& m : *table) m.reset();
    std::memcpy(last_, item, 20);
  }
  void Read(Decoder* d, uint8_t* item) override {
    uint8_t p[20];
    std::memcpy(p, last_, 20);
    const int32_t dx = ic_dx_.Decompress(d, Median3(last_dx_));
    PutLe<int32_t>(p, int32_t(uint32_t(GetLe<int32_t>(p)) + uint32_t(dx)));
    uint32_t k = ic_dx_.K();
    const int32_t dy = ic_dy_.Decompress(d, Median3(last_dy_), k < 19 ? k : 19);
    PutLe<int32_t>(p + 4, int32_t(uint32_t(GetLe<int32_t>(p + 4)) + uint32_t(dy)));
    k = (k + ic_dy_.K()) / 2;
    PutLe<int32_t>(p + 8, ic_z_.Decompress(d, GetLe<int32_t>(last_ + 8), k < 19 ? k : 19));
    const uint32_t changed = d->DecodeSymbol(&changed_);
    if (changed) {
      if (changed & 32) PutLe<uint16_t>(p + 12, uint16_t(ic_intensity_.Decompress(d, GetLe<uint16_t>(last_ + 12))));
      if (changed & 16) p[14] = uint8_t(d->DecodeSymbol(Lazy(&bit_byte_, last_[14])));
      if (changed & 8) p[15] = uint8_t(d->DecodeSymbol(Lazy(&classification_, last_[15])));
      if (changed & 4) p[16] = uint8_t(ic_scan_angle_.Decompress(d, last_[16], k < 3));
      if (changed & 2) p[17] = uint8_t(d->DecodeSymbol(Lazy(&user_data_, last_[17])));
      if (changed & 1) PutLe<uint16_t>(p + 18, uint16_t(ic_point_source_.Decompress(d, GetLe<uint16_t>(last_ + 18))));
    }
    last_dx_[incr_] = dx;
    last_dy_[incr_] = dy;
    incr_ = (incr_ + 1) % 3;
    std::memcpy(last_, p, 20);
    std::memcpy(item, p, 20);
  }

 private:
  using Table = std::unique_ptr<SymbolModel>[256];
  static SymbolModel* Lazy(Table* t, uint8_t key) { return LazyModel(&(*t)[key], 256); }
  // LASzip's comparison order, which also fixes which of two equal values is taken.
  static int32_t Median3(const int32_t* v) {
    if (v[0] < v[1]) return v[1] < v[2] ? v[1] : v[0] < v[2] ? v[2] : v[0];
    return v[0] < v[2] ? v[0] : v[1] < v[2] ? v[2] : v[1];
  }
  uint8_t last_[20];
  int32_t last_dx_[3], last_dy_[3];
  int incr_ = 0;
  IntegerDecoder ic_dx_, ic_dy_, ic_z_, ic_intensity_, ic_scan_angle_, ic_point_source_;
  SymbolModel changed_{64};
  Table bit_byte_, classification_, user_data_;
};

class GpsTime11V1 : public ItemDecoder {
  static constexpr int kMultiMax = 512;

 public:
  GpsTime11V1() : multi_(kMultiMax), zero_diff_(3), ic_(32, 6) {}
  void Init(const uint8_t* item) override {
    multi_.Init();
    zero_diff_.Init();
    ic_.Init();
    diff_ = 0;
    extreme_ = 0;
    time_ = GetLe<int64_t>(item);
  }
  void Read(Decoder* d, uint8_t* item) override {
    if (diff_ == 0) {
      const uint32_t multi = d->DecodeSymbol(&zero_diff_);
      if (multi == 1) {
        diff_ = ic_.Decompress(d, 0, 0);
        time_ += diff_;
      } else if (multi == 2) {
        time_ = int64_t(d->ReadInt64());
      }
    } else {
      const int32_t multi = int32_t(d->DecodeSymbol(&multi_));
      if (multi < kMultiMax - 2) {
        int32_t diff;
        if (multi == 1) {
          diff = ic_.Decompress(d, diff_, 1);
          diff_ = diff;
          extreme_ = 0;
        } else if (multi == 0) {
          diff = ic_.Decompress(d, diff_ / 4, 2);
          if (++extreme_ > 3) diff_ = diff, extreme_ = 0;
        } else {
          diff = ic_.Decompress(d, int32_t(uint32_t(multi) * uint32_t(diff_)), multi < 10 ? 3 : multi < 50 ? 4 : 5);
          if (multi == kMultiMax - 3 && ++extreme_ > 3) diff_ = diff, extreme_ = 0;
        }
        time_ += diff;
      } else if (multi < kMultiMax - 1) {
        time_ = int64_t(d->ReadInt64());
      }
    }
    PutLe<int64_t>(item, time_);
  }

 private:
  SymbolModel multi_, zero_diff_;
  IntegerDecoder ic_;
  int32_t diff_ = 0, extreme_ = 0;
  int64_t time_ = 0;
};

class Rgb12V1 : public ItemDecoder {
 public:
  Rgb12V1() : used_(64), ic_(8, 6) {}
  void Init(const uint8_t* item) override {
    used_.Init();
    ic_.Init();
    std::memcpy(last_, item, 6);
  }
  void Read(Decoder* d, uint8_t* item) override {
    const uint32_t sym = d->DecodeSymbol(&used_);
    uint16_t c[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t lo = (sym >> (2 * k)) & 1 ? uint32_t(ic_.Decompress(d, last_[k] & 255, 2 * k)) : last_[k] & 0xFF;
      const uint32_t hi = (sym >> (2 * k + 1)) & 1 ? uint32_t(ic_.Decompress(d, last_[k] >> 8, 2 * k + 1)) << 8
                                                   : last_[k] & 0xFF00u;
      c[k] = uint16_t((lo & 0xFF) | hi);
    }
    std::memcpy(item, c, 6);
    std::memcpy(last_, c, 6);
  }

 private:
  SymbolModel used_;
  IntegerDecoder ic_;
  uint16_t last_[3];
};

class BytesV1 : public ItemDecoder {
 public:
  explicit BytesV1(int n) : ic_(8, uint32_t(n)), last_(size_t(n)) {}
  void Init(const uint8_t* item) override {
    ic_.Init();
    std::memcpy(last_.data(), item, last_.size());
  }
  void Read(Decoder* d, uint8_t* item) override {
    for (size_t i = 0; i < last_.size(); ++i) item[i] = last_[i] = uint8_t(ic_.Decompress(d, last_[i], uint32_t(i)));
  }

 private:
  IntegerDecoder ic_;
  std::vector<uint8_t> last_;
};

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

// The fields of a format 6-10 point that the predictors use.
struct Point14State {
  int32_t x = 0, y = 0, z = 0;
  uint16_t intensity = 0;
  uint8_t ret = 0, nret = 0, class_flags = 0, channel = 0, scan_dir = 0, edge = 0, classification = 0, user_data = 0;
  int16_t scan_angle = 0;
  uint16_t point_source = 0;
  int64_t gps = 0;  // the double's bits
  bool gps_change = false;

  static Point14State Unpack(const uint8_t* p) {
    Point14State s;
    s.x = GetLe<int32_t>(p);
    s.y = GetLe<int32_t>(p + 4);
    s.z = GetLe<int32_t>(p + 8);
    s.intensity = GetLe<uint16_t>(p + 12);
    s.ret = p[14] & 15;
    s.nret = p[14] >> 4;
    s.class_flags = p[15] & 15;
    s.channel = (p[15] >> 4) & 3;
    s.scan_dir = (p[15] >> 6) & 1;
    s.edge = p[15] >> 7;
    s.classification = p[16];
    s.user_data = p[17];
    s.scan_angle = GetLe<int16_t>(p + 18);
    s.point_source = GetLe<uint16_t>(p + 20);
    s.gps = GetLe<int64_t>(p + 22);
    return s;
  }
  void Pack(uint8_t* p) const {
    PutLe<int32_t>(p, x);
    PutLe<int32_t>(p + 4, y);
    PutLe<int32_t>(p + 8, z);
    PutLe<uint16_t>(p + 12, intensity);
    p[14] = uint8_t(ret | (nret << 4));
    p[15] = uint8_t(class_flags | (channel << 4) | (scan_dir << 6) | (edge << 7));
    p[16] = classification;
    p[17] = user_data;
    PutLe<int16_t>(p + 18, scan_angle);
    PutLe<uint16_t>(p + 20, point_source);
    PutLe<int64_t>(p + 22, gps);
  }
};

class Point14 {
  struct Context {
    Point14State last;
    std::unique_ptr<SymbolModel> changed[8], nret[16], rnum[16], cls[64], flags[64], user[64];
    SymbolModel channel{3}, rnum_gps_same{13};
    IntegerDecoder ic_dx{32, 2}, ic_dy{32, 22}, ic_z{32, 20}, ic_intensity{16, 4}, ic_scan_angle{16, 2}, ic_source{16};
    Median5 mx[12], my[12];
    int32_t last_z[8];
    uint16_t last_intensity[8];
    GpsSequences gps{true};

    explicit Context(const Point14State& from) {
      for (auto& m : changed) {
        m = std::make_unique<SymbolModel>(128);
        m->Init();
      }
      channel.Init();
      rnum_gps_same.Init();
      for (IntegerDecoder* ic : {&ic_dx, &ic_dy, &ic_z, &ic_intensity, &ic_scan_angle, &ic_source}) ic->Init();
      for (int i = 0; i < 12; ++i) mx[i].Init(), my[i].Init();
      std::fill(last_z, last_z + 8, from.z);
      std::fill(last_intensity, last_intensity + 8, from.intensity);
      gps.Init(from.gps);
      last = from;
      last.gps_change = false;
    }
  };

 public:
  static constexpr int kLayers = 9;
  enum { kXY, kZ, kClass, kFlags, kIntensity, kScanAngle, kUserData, kSource, kGps };
  Layer layers[kLayers];

  // The first point of the chunk; returns its scanner channel (the context of every item).
  uint32_t Init(const uint8_t* item) {
    const Point14State s = Point14State::Unpack(item);
    current_ = s.channel;
    ctx_[current_] = std::make_unique<Context>(s);
    return current_;
  }

  uint32_t Read(uint8_t* item) {
    Context* c = ctx_[current_].get();
    Decoder* d = layers[kXY].d.get();
    // Which fields changed, in the context of the last point's return (single, first, last or
    // intermediate) and whether its GPS time changed.
    uint32_t lpr = (c->last.ret == 1 ? 1 : 0) + (c->last.ret >= c->last.nret ? 2 : 0) + (c->last.gps_change ? 4 : 0);
    const uint32_t changed = d->DecodeSymbol(c->changed[lpr].get());
    if (changed & (1 << 6)) {
      const uint32_t ch = (current_ + d->DecodeSymbol(&c->channel) + 1) % 4;
      if (!ctx_[ch]) ctx_[ch] = std::make_unique<Context>(c->last);
      current_ = ch;
      c = ctx_[ch].get();
      c->last.channel = uint8_t(ch);
    }
    Point14State& p = c->last;
    const bool source_change = changed & (1 << 5), gps_change = changed & (1 << 4), angle_change = changed & (1 << 3);
    const uint32_t last_n = p.nret, last_r = p.ret;
    uint32_t n = last_n, r = last_r;
    if (changed & (1 << 2)) n = p.nret = uint8_t(d->DecodeSymbol(LazyModel(&c->nret[last_n], 16)));
    switch (changed & 3) {
      case 0: break;
      case 1: r = (last_r + 1) % 16; break;
      case 2: r = (last_r + 15) % 16; break;
      default:
        if (gps_change) r = d->DecodeSymbol(LazyModel(&c->rnum[last_r], 16));
        else r = (last_r + d->DecodeSymbol(&c->rnum_gps_same) + 2) % 16;
    }
    p.ret = uint8_t(r);
    const uint32_t m = kReturnMap6[n][r], l = ReturnLevel8(n, r);
    const uint32_t cpr = (r == 1 ? 1 : 0) + (r >= n ? 2 : 0);
    const uint32_t mi = (m << 1) | (gps_change ? 1 : 0);
    int32_t diff = c->ic_dx.Decompress(d, c->mx[mi].Get(), n == 1);
    p.x = int32_t(uint32_t(p.x) + uint32_t(diff));
    c->mx[mi].Add(diff);
    uint32_t k = c->ic_dx.K();
    diff = c->ic_dy.Decompress(d, c->my[mi].Get(), (n == 1) + (k < 20 ? k & ~1u : 20));
    p.y = int32_t(uint32_t(p.y) + uint32_t(diff));
    c->my[mi].Add(diff);
    if (Decoder* dz = layers[kZ].d.get()) {
      k = (c->ic_dx.K() + c->ic_dy.K()) / 2;
      p.z = c->ic_z.Decompress(dz, c->last_z[l], (n == 1) + (k < 18 ? k & ~1u : 18));
      c->last_z[l] = p.z;
    }
    if (Decoder* dc = layers[kClass].d.get()) {
      const uint32_t key = ((p.classification & 0x1F) << 1) + (cpr == 3 ? 1 : 0);
      p.classification = uint8_t(dc->DecodeSymbol(LazyModel(&c->cls[key], 256)));
    }
    if (Decoder* df = layers[kFlags].d.get()) {
      const uint32_t key = (uint32_t(p.edge) << 5) | (uint32_t(p.scan_dir) << 4) | p.class_flags;
      const uint32_t f = df->DecodeSymbol(LazyModel(&c->flags[key], 64));
      p.edge = (f >> 5) & 1;
      p.scan_dir = (f >> 4) & 1;
      p.class_flags = f & 15;
    }
    if (Decoder* di = layers[kIntensity].d.get()) {
      const uint32_t key = (cpr << 1) | (gps_change ? 1 : 0);
      p.intensity = uint16_t(c->ic_intensity.Decompress(di, c->last_intensity[key], cpr));
      c->last_intensity[key] = p.intensity;
    }
    if (Decoder* da = layers[kScanAngle].d.get(); da && angle_change)
      p.scan_angle = int16_t(uint16_t(c->ic_scan_angle.Decompress(da, p.scan_angle, gps_change)));
    if (Decoder* du = layers[kUserData].d.get())
      p.user_data = uint8_t(du->DecodeSymbol(LazyModel(&c->user[p.user_data / 4], 256)));
    if (Decoder* ds = layers[kSource].d.get(); ds && source_change)
      p.point_source = uint16_t(c->ic_source.Decompress(ds, p.point_source));
    if (Decoder* dg = layers[kGps].d.get(); dg && gps_change) {
      p.gps = c->gps.Read(dg);
    }
    p.Pack(item);
    p.gps_change = gps_change;
    return current_;
  }

 private:
  std::unique_ptr<Context> ctx_[4];
  uint32_t current_ = 0;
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

class LayeredBytes : public LayeredItem {
  // kind 0: RGB14 (6 bytes), 1: RGBNIR14 (8 bytes), 2: BYTE14 (n bytes)
  struct Context {
    std::vector<uint8_t> last;
    std::unique_ptr<RgbModels> rgb;
    SymbolModel nir_used{4};
    std::unique_ptr<SymbolModel> nir[2];
    std::vector<std::unique_ptr<SymbolModel>> bytes;
  };

 public:
  LayeredBytes(int kind, int size) : kind_(kind), size_(size) {
    layers.resize(kind == 0 ? 1 : kind == 1 ? 2 : size_t(size));
  }
  void Init(const uint8_t* item, uint32_t context) override {
    current_ = context;
    Create(context, item);
  }
  void Read(uint8_t* item, uint32_t context) override {
    // When the channel switches to one already seen, LASzip keeps predicting from (and
    // updating) the previous channel's last item while using the new channel's models; its
    // writer does the same, so a reader must too.
    std::vector<uint8_t>* last = &ctx_[current_]->last;
    if (context != current_) {
      current_ = context;
      if (!ctx_[current_]) {
        Create(current_, last->data());
        last = &ctx_[current_]->last;
      }
    }
    Context* c = ctx_[current_].get();
    uint8_t* lp = last->data();
    if (kind_ == 2) {
      for (int i = 0; i < size_; ++i) {
        if (Decoder* d = layers[size_t(i)].d.get()) lp[i] = Fold(lp[i] + int32_t(d->DecodeSymbol(c->bytes[size_t(i)].get())));
        item[i] = lp[i];
      }
      return;
    }
    uint16_t prev[4], now[4];
    std::memcpy(prev, lp, size_t(size_));
    std::memcpy(now, lp, size_t(size_));
    if (Decoder* d = layers[0].d.get()) DecodeRgb(d, c->rgb.get(), prev, now);
    if (kind_ == 1) {
      if (Decoder* d = layers[1].d.get()) {
        const uint32_t sym = d->DecodeSymbol(&c->nir_used);
        uint16_t v = (sym & 1) ? uint16_t(Fold(int32_t(d->DecodeSymbol(c->nir[0].get())) + (prev[3] & 255)))
                               : uint16_t(prev[3] & 0xFF);
        if (sym & 2) v |= uint16_t(Fold(int32_t(d->DecodeSymbol(c->nir[1].get())) + (prev[3] >> 8))) << 8;
        else v |= prev[3] & 0xFF00;
        now[3] = v;
      }
    }
    std::memcpy(lp, now, size_t(size_));
    std::memcpy(item, now, size_t(size_));
  }

 private:
  void Create(uint32_t context, const uint8_t* from) {
    auto c = std::make_unique<Context>();
    c->last.assign(from, from + size_);
    if (kind_ <= 1) c->rgb = std::make_unique<RgbModels>();
    if (kind_ == 1) {
      c->nir_used.Init();
      for (auto& m : c->nir) LazyModel(&m, 256);
    }
    if (kind_ == 2)
      for (int i = 0; i < size_; ++i) {
        c->bytes.push_back(nullptr);
        LazyModel(&c->bytes.back(), 256);
      }
    ctx_[context] = std::move(c);
  }
  int kind_, size_;
  std::unique_ptr<Context> ctx_[4];
  uint32_t current_ = 0;
};

void DecodeLayeredChunk(const LazInfo& info, const uint8_t* data, size_t size, size_t count, uint8_t* records,
                        const std::string& name) {
  const size_t rec = size_t(info.RecordLength());
  DIMKIT_REQUIRE(size >= rec, name, ": LAZ chunk of ", size, " bytes is shorter than one point (", rec, ")");
  std::memcpy(records, data, rec);
  if (count == 1) return;
  LayerCursor cursor(data + rec, size - rec, &name);
  const uint32_t stated = cursor.Size();
  DIMKIT_REQUIRE(stated == count, name, ": the LAZ chunk says it holds ", stated, " points, the chunk table ", count);
  Point14 point;
  std::vector<std::unique_ptr<LayeredItem>> rest;
  std::vector<size_t> offsets;
  size_t offset = info.items[0].size;
  for (size_t k = 1; k < info.items.size(); ++k) {
    const LazItem& it = info.items[k];
    const int kind = it.type == kRgb14 ? 0 : it.type == kRgbNir14 ? 1 : 2;
    rest.push_back(std::make_unique<LayeredBytes>(kind, it.size));
    offsets.push_back(offset);
    offset += it.size;
  }
  for (Layer& l : point.layers) l.size = cursor.Size();
  for (auto& item : rest)
    for (Layer& l : item->layers) l.size = cursor.Size();
  DIMKIT_REQUIRE(point.layers[Point14::kXY].size > 0, name, ": LAZ chunk of ", count,
                 " points has an empty coordinate layer (corrupt)");
  for (Layer& l : point.layers) cursor.Take(&l, true);
  for (auto& item : rest)
    for (Layer& l : item->layers) cursor.Take(&l, true);
  uint32_t context = point.Init(records);
  for (size_t k = 0; k < rest.size(); ++k) rest[k]->Init(records + offsets[k], context);
  for (size_t i = 1; i < count; ++i) {
    uint8_t* r = records + i * rec;
    context = point.Read(r);
    for (size_t k = 0; k < rest.size(); ++k) rest[k]->Read(r + offsets[k], context);
  }
}
}  // namespace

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
  const size_t rec = size_t(info.RecordLength());
  // The chunk's first point is stored raw; the decoder starts after it.
  DIMKIT_REQUIRE(size >= rec, name, ": LAZ chunk of ", size, " bytes is shorter than one point (", rec, ")");
  std::memcpy(records, data, rec);
  std::vector<std::unique_ptr<ItemDecoder>> items;
  size_t offset = 0;
  std::vector<size_t> offsets;
  for (const LazItem& it : info.items) {
    const bool v1 = it.version == 1;
    if (it.type == kPoint10) items.push_back(v1 ? std::unique_ptr<ItemDecoder>(new Point10V1) : std::make_unique<Point10>());
    else if (it.type == kGpsTime11) items.push_back(v1 ? std::unique_ptr<ItemDecoder>(new GpsTime11V1) : std::make_unique<GpsTime11>());
    else if (it.type == kRgb12) items.push_back(v1 ? std::unique_ptr<ItemDecoder>(new Rgb12V1) : std::make_unique<Rgb12>());
    else items.push_back(v1 ? std::unique_ptr<ItemDecoder>(new BytesV1(it.size)) : std::make_unique<Bytes>(it.size));
    items.back()->Init(records + offset);
    offsets.push_back(offset);
    offset += it.size;
  }
  if (count == 1) return;
  Decoder d(data + rec, size - rec, &name);
  for (size_t i = 1; i < count; ++i) {
    uint8_t* r = records + i * rec;
    for (size_t k = 0; k < items.size(); ++k) items[k]->Read(&d, r + offsets[k]);
  }
}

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
