// The layered items after POINT14: RGB14, RGBNIR14 and BYTE14 (version 3).
#include <cstring>
#include <memory>
#include <vector>

#include "io/laz/decoder.h"
#include "io/laz/items.h"
#include "io/laz/layered.h"
#include "io/laz/predictors.h"
#include "io/laz/rgb.h"
#include "io/little_endian.h"

namespace dimkit::io::laz {
namespace {

class LayeredBytes : public LayeredItem {
 public:
  enum class Kind { kRgb14, kRgbNir14, kByte14 };  // 6 bytes, 8 bytes, n bytes

 private:
  struct Context {
    std::vector<uint8_t> last;
    std::unique_ptr<RgbModels> rgb;
    SymbolModel nir_used{4};
    std::unique_ptr<SymbolModel> nir[2];
    std::vector<std::unique_ptr<SymbolModel>> bytes;
  };

 public:
  LayeredBytes(Kind kind, int size) : kind_(kind), size_(size) {
    layers.resize(kind == Kind::kRgb14 ? 1 : kind == Kind::kRgbNir14 ? 2 : size_t(size));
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
    if (kind_ == Kind::kByte14) {
      for (int i = 0; i < size_; ++i) {
        if (Decoder* d = layers[size_t(i)].d.get()) lp[i] = Fold(lp[i] + int32_t(d->DecodeSymbol(c->bytes[size_t(i)].get())));
        item[i] = lp[i];
      }
      return;
    }
    uint16_t prev[4], now[4];
    GetLe16(lp, prev, size_t(size_) / 2);
    GetLe16(lp, now, size_t(size_) / 2);
    if (Decoder* d = layers[0].d.get()) DecodeRgb(d, c->rgb.get(), prev, now);
    if (kind_ == Kind::kRgbNir14) {
      if (Decoder* d = layers[1].d.get()) {
        const uint32_t sym = d->DecodeSymbol(&c->nir_used);
        uint16_t v = (sym & 1) ? uint16_t(Fold(int32_t(d->DecodeSymbol(c->nir[0].get())) + (prev[3] & 255)))
                               : uint16_t(prev[3] & 0xFF);
        if (sym & 2) v |= uint16_t(Fold(int32_t(d->DecodeSymbol(c->nir[1].get())) + (prev[3] >> 8))) << 8;
        else v |= prev[3] & 0xFF00;
        now[3] = v;
      }
    }
    PutLe16(lp, now, size_t(size_) / 2);
    PutLe16(item, now, size_t(size_) / 2);
  }

 private:
  void Create(uint32_t context, const uint8_t* from) {
    auto c = std::make_unique<Context>();
    c->last.assign(from, from + size_);
    if (kind_ != Kind::kByte14) c->rgb = std::make_unique<RgbModels>();
    if (kind_ == Kind::kRgbNir14) {
      c->nir_used.Init();
      for (auto& m : c->nir) LazyModel(&m, 256);
    }
    if (kind_ == Kind::kByte14)
      for (int i = 0; i < size_; ++i) {
        c->bytes.push_back(nullptr);
        LazyModel(&c->bytes.back(), 256);
      }
    ctx_[context] = std::move(c);
  }
  Kind kind_;
  int size_;
  std::unique_ptr<Context> ctx_[4];
  uint32_t current_ = 0;
};

}  // namespace

std::unique_ptr<LayeredItem> MakeLayeredItem(uint16_t type, int size) {
  using Kind = LayeredBytes::Kind;
  return std::make_unique<LayeredBytes>(type == kRgb14 ? Kind::kRgb14 : type == kRgbNir14 ? Kind::kRgbNir14 : Kind::kByte14,
                                        size);
}

}  // namespace dimkit::io::laz
