// The GPS time sequences of GPSTIME11 v2 and POINT14 v3 (one decoder for both codings).
#pragma once

#include <algorithm>
#include <cstdint>

#include "io/laz/decoder.h"

namespace dimkit::io::laz {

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

}  // namespace dimkit::io::laz
