// RGB12 (point formats 2, 3, 5: three 16-bit channels): version 2 and version 1.
#include <algorithm>
#include <cstring>
#include <memory>

#include "io/laz/decoder.h"
#include "io/laz/items.h"
#include "io/laz/predictors.h"
#include "io/laz/rgb.h"
#include "io/little_endian.h"

namespace dimkit::io::laz {
namespace {

class Rgb12V2 : public ItemDecoder {
 public:
  void Init(const uint8_t* item) override {
    models_ = std::make_unique<RgbModels>();
    GetLe16(item, last_, 3);
  }
  void Read(Decoder* d, uint8_t* item) override {
    uint16_t c[3];
    DecodeRgb(d, models_.get(), last_, c);
    PutLe16(item, c, 3);
    std::copy(c, c + 3, last_);
  }

 private:
  std::unique_ptr<RgbModels> models_;
  uint16_t last_[3];
};


class Rgb12V1 : public ItemDecoder {
 public:
  Rgb12V1() : used_(64), ic_(8, 6) {}
  void Init(const uint8_t* item) override {
    used_.Init();
    ic_.Init();
    GetLe16(item, last_, 3);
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
    PutLe16(item, c, 3);
    std::copy(c, c + 3, last_);
  }

 private:
  SymbolModel used_;
  IntegerDecoder ic_;
  uint16_t last_[3];
};

}  // namespace

std::unique_ptr<ItemDecoder> MakeRgb12Decoder(uint16_t version) {
  if (version == 1) return std::make_unique<Rgb12V1>();
  return std::make_unique<Rgb12V2>();
}

}  // namespace dimkit::io::laz
