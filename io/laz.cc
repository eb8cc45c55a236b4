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
  static SymbolModel* Model(Table* t, uint8_t key) {
    auto& m = (*t)[key];
    if (!m) {
      m = std::make_unique<SymbolModel>(256);
      m->Init();
    }
    return m.get();
  }
  uint8_t last_[20];
  uint16_t last_intensity_[16];
  int32_t last_height_[8];
  Median5 last_dx_[16], last_dy_[16];
  SymbolModel changed_{64};
  IntegerDecoder ic_intensity_, ic_point_source_, ic_dx_, ic_dy_, ic_z_;
  std::unique_ptr<SymbolModel> scan_angle_[2];
  Table bit_byte_, classification_, user_data_;
};

class GpsTime11 : public ItemDecoder {
  static constexpr int kMulti = 500, kMultiMinus = -10;
  static constexpr int kUnchanged = kMulti - kMultiMinus + 1, kCodeFull = kMulti - kMultiMinus + 2;
  static constexpr int kTotal = kMulti - kMultiMinus + 6;

 public:
  GpsTime11() : multi_(kTotal), zero_diff_(6), ic_(32, 9) {}
  void Init(const uint8_t* item) override {
    last_ = next_ = 0;
    std::fill(diff_, diff_ + 4, 0);
    std::fill(extreme_, extreme_ + 4, 0);
    multi_.Init();
    zero_diff_.Init();
    ic_.Init();
    time_[0] = GetLe<int64_t>(item);
    time_[1] = time_[2] = time_[3] = 0;
  }
  void Read(Decoder* d, uint8_t* item) override {
    ReadTime(d);
    PutLe<int64_t>(item, time_[last_]);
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
  void ReadTime(Decoder* d) {
    // Times are integer steps of the last difference (a multiple, or a small negative one), in
    // up to four interleaved sequences (several scanners, or returns out of order).
    for (;;) {
      if (diff_[last_] == 0) {
        const int32_t multi = int32_t(d->DecodeSymbol(&zero_diff_));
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
        return;
      }
      int32_t multi = int32_t(d->DecodeSymbol(&multi_));
      if (multi == 1) {
        time_[last_] += ic_.Decompress(d, diff_[last_], 1);
        extreme_[last_] = 0;
      } else if (multi < kUnchanged) {
        int32_t diff;
        if (multi == 0) {
          diff = ic_.Decompress(d, 0, 7);
          if (++extreme_[last_] > 3) diff_[last_] = diff, extreme_[last_] = 0;
        } else if (multi < kMulti) {
          diff = ic_.Decompress(d, int32_t(uint32_t(multi) * uint32_t(diff_[last_])), multi < 10 ? 2 : 3);
        } else if (multi == kMulti) {
          diff = ic_.Decompress(d, int32_t(uint32_t(kMulti) * uint32_t(diff_[last_])), 4);
          if (++extreme_[last_] > 3) diff_[last_] = diff, extreme_[last_] = 0;
        } else {
          multi = kMulti - multi;
          if (multi > kMultiMinus) {
            diff = ic_.Decompress(d, int32_t(uint32_t(multi) * uint32_t(diff_[last_])), 5);
          } else {
            diff = ic_.Decompress(d, int32_t(uint32_t(kMultiMinus) * uint32_t(diff_[last_])), 6);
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
      return;
    }
  }
  SymbolModel multi_, zero_diff_;
  IntegerDecoder ic_;
  int64_t time_[4];
  int32_t diff_[4], extreme_[4];
  uint32_t last_ = 0, next_ = 0;
};

class Rgb12 : public ItemDecoder {
 public:
  Rgb12() : used_(128) {
    for (auto& m : diff_) m = std::make_unique<SymbolModel>(256);
  }
  void Init(const uint8_t* item) override {
    used_.Init();
    for (auto& m : diff_) m->Init();
    std::memcpy(last_, item, 6);
  }
  void Read(Decoder* d, uint8_t* item) override {
    const uint32_t sym = d->DecodeSymbol(&used_);
    uint16_t c[3];
    // Low and high bytes of red; green and blue predicted from red's change when they differ.
    c[0] = (sym & 1) ? uint16_t(Fold(int32_t(d->DecodeSymbol(diff_[0].get())) + (last_[0] & 255))) : uint16_t(last_[0] & 0xFF);
    if (sym & 2) c[0] |= uint16_t(Fold(int32_t(d->DecodeSymbol(diff_[1].get())) + (last_[0] >> 8))) << 8;
    else c[0] |= last_[0] & 0xFF00;
    if (sym & 64) {
      int32_t diff = (c[0] & 0xFF) - (last_[0] & 0xFF);
      if (sym & 4) c[1] = Fold(int32_t(d->DecodeSymbol(diff_[2].get())) + Clamp8(diff + (last_[1] & 255)));
      else c[1] = last_[1] & 0xFF;
      if (sym & 16) {
        const int32_t corr = int32_t(d->DecodeSymbol(diff_[4].get()));
        diff = (diff + ((c[1] & 0xFF) - (last_[1] & 0xFF))) / 2;
        c[2] = Fold(corr + Clamp8(diff + (last_[2] & 255)));
      } else {
        c[2] = last_[2] & 0xFF;
      }
      diff = (c[0] >> 8) - (last_[0] >> 8);
      if (sym & 8) c[1] |= uint16_t(Fold(int32_t(d->DecodeSymbol(diff_[3].get())) + Clamp8(diff + (last_[1] >> 8)))) << 8;
      else c[1] |= last_[1] & 0xFF00;
      if (sym & 32) {
        const int32_t corr = int32_t(d->DecodeSymbol(diff_[5].get()));
        diff = (diff + ((c[1] >> 8) - (last_[1] >> 8))) / 2;
        c[2] |= uint16_t(Fold(corr + Clamp8(diff + (last_[2] >> 8)))) << 8;
      } else {
        c[2] |= last_[2] & 0xFF00;
      }
    } else {
      c[1] = c[2] = c[0];
    }
    std::memcpy(item, c, 6);
    std::memcpy(last_, c, 6);
  }

 private:
  SymbolModel used_;
  std::unique_ptr<SymbolModel> diff_[6];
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
  DIMKIT_REQUIRE(info.compressor == 1 || info.compressor == 2, name, ": LAZ compressor ", info.compressor,
                 info.compressor == 3 ? " (layered chunks, point formats 6-10) is not supported yet"
                                      : " is unknown (expected 1 or 2, point-wise)",
                 "; decompress it to LAS first, e.g. with 'laszip -i in.laz -o out.las'");
  for (const LazItem& it : info.items) {
    const bool known = it.type == kPoint10 || it.type == kGpsTime11 || it.type == kRgb12 || it.type == kByte;
    DIMKIT_REQUIRE(known, name, ": LAZ item ", ItemName(it.type), " (type ", it.type, ") is not supported");
    DIMKIT_REQUIRE(it.version == 2, name, ": LAZ item ", ItemName(it.type), " version ", it.version,
                   " is not supported (version 2 is; decompress with 'laszip -i in.laz -o out.las')");
    const int want = it.type == kPoint10 ? 20 : it.type == kGpsTime11 ? 8 : it.type == kRgb12 ? 6 : -1;
    DIMKIT_REQUIRE(want < 0 || it.size == want, name, ": LAZ item ", ItemName(it.type), " of ", it.size,
                   " bytes, expected ", want);
    DIMKIT_REQUIRE(it.size > 0, name, ": LAZ item ", ItemName(it.type), " of 0 bytes");
  }
  DIMKIT_REQUIRE(!info.items.empty() && info.items[0].type == kPoint10, name,
                 ": the first LAZ item is not POINT10");
  return info;
}

void DecodeLazChunk(const LazInfo& info, const uint8_t* data, size_t size, size_t count, uint8_t* records,
                    const std::string& name) {
  if (count == 0) return;
  const size_t rec = size_t(info.RecordLength());
  // The chunk's first point is stored raw; the decoder starts after it.
  DIMKIT_REQUIRE(size >= rec, name, ": LAZ chunk of ", size, " bytes is shorter than one point (", rec, ")");
  std::memcpy(records, data, rec);
  std::vector<std::unique_ptr<ItemDecoder>> items;
  size_t offset = 0;
  std::vector<size_t> offsets;
  for (const LazItem& it : info.items) {
    if (it.type == kPoint10) items.push_back(std::make_unique<Point10>());
    else if (it.type == kGpsTime11) items.push_back(std::make_unique<GpsTime11>());
    else if (it.type == kRgb12) items.push_back(std::make_unique<Rgb12>());
    else items.push_back(std::make_unique<Bytes>(it.size));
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

std::vector<uint64_t> DecodeLazChunkTable(const uint8_t* t, size_t size, const std::string& name) {
  DIMKIT_REQUIRE(size >= 8, name, ": LAZ chunk table truncated (", size, " bytes)");
  const uint32_t version = GetLe<uint32_t>(t), n = GetLe<uint32_t>(t + 4);
  DIMKIT_REQUIRE(version == 0, name, ": LAZ chunk table version ", version, " is unknown (expected 0)");
  DIMKIT_REQUIRE(n < (1u << 26), name, ": LAZ chunk table claims ", n, " chunks");
  std::vector<uint64_t> sizes(n);
  if (n == 0) return sizes;
  Decoder d(t + 8, size - 8, &name);
  IntegerDecoder ic(32, 2);
  ic.Init();
  int32_t prev = 0;
  for (uint32_t i = 0; i < n; ++i) {
    prev = ic.Decompress(&d, prev, 1);
    sizes[i] = uint32_t(prev);
  }
  return sizes;
}

}  // namespace dimkit::io
