// POINT10 (point formats 0-5's 20 core bytes): version 2 (LASzip 2.x) and version 1.
#include <cstring>
#include <memory>

#include "io/laz/decoder.h"
#include "io/laz/items.h"
#include "io/laz/predictors.h"

namespace dimkit::io::laz {
namespace {

class Point10V2 : public ItemDecoder {
 public:
  Point10V2() : ic_intensity_(16, 4), ic_point_source_(16), ic_dx_(32, 2), ic_dy_(32, 22), ic_z_(32, 20) {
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

}  // namespace

std::unique_ptr<ItemDecoder> MakePoint10Decoder(uint16_t version) {
  if (version == 1) return std::make_unique<Point10V1>();
  return std::make_unique<Point10V2>();
}

}  // namespace dimkit::io::laz
