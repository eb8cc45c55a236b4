// POINT14 v3, the first item of the layered compressor: x, y and the returns, z,
// classification, flags, intensity, scan angle, user data, point source and GPS time, each in
// its own layer, predicted per scanner channel.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>

#include "io/laz/decoder.h"
#include "io/laz/gps_sequences.h"
#include "io/laz/layered.h"
#include "io/laz/predictors.h"

namespace dimkit::io::laz {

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

}  // namespace dimkit::io::laz
