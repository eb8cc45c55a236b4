// BYTE (the extra bytes of a record): version 2 and version 1.
#include <cstring>
#include <memory>
#include <vector>

#include "io/laz/decoder.h"
#include "io/laz/items.h"
#include "io/laz/predictors.h"

namespace dimkit::io::laz {
namespace {

class BytesV2 : public ItemDecoder {
 public:
  explicit BytesV2(int n) : last_(n) {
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

}  // namespace

std::unique_ptr<ItemDecoder> MakeBytesDecoder(uint16_t version, int size) {
  if (version == 1) return std::make_unique<BytesV1>(size);
  return std::make_unique<BytesV2>(size);
}

}  // namespace dimkit::io::laz
