// GPSTIME11 (8 bytes, the double GPS time as its integer bits): version 2 and version 1.
#include <memory>

#include "io/laz/decoder.h"
#include "io/laz/gps_sequences.h"
#include "io/laz/items.h"

namespace dimkit::io::laz {
namespace {

class GpsTime11V2 : public ItemDecoder {
 public:
  void Init(const uint8_t* item) override { gps_.Init(GetLe<int64_t>(item)); }
  void Read(Decoder* d, uint8_t* item) override { PutLe<int64_t>(item, gps_.Read(d)); }

 private:
  GpsSequences gps_{false};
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

}  // namespace

std::unique_ptr<ItemDecoder> MakeGpsTime11Decoder(uint16_t version) {
  if (version == 1) return std::make_unique<GpsTime11V1>();
  return std::make_unique<GpsTime11V2>();
}

}  // namespace dimkit::io::laz
