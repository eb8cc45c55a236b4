// RGB as LASzip predicts it (RGB12 v2 and the layered RGB14 / RGBNIR14): the models and the decode
// of one colour from the last.
#pragma once

#include <cstdint>
#include <memory>

#include "io/laz/decoder.h"
#include "io/laz/predictors.h"

namespace dimkit::io::laz {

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
inline void DecodeRgb(Decoder* d, RgbModels* m, const uint16_t* last, uint16_t* c) {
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

}  // namespace dimkit::io::laz
