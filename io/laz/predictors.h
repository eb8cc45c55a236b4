// The predictors the point items of both compressors share: the streaming median of x and y
// steps, the return contexts, byte folding.
#pragma once

#include <algorithm>
#include <cstdint>

namespace dimkit::io::laz {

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

}  // namespace dimkit::io::laz
