#include "core/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dimkit {

namespace {

template <typename T>
double Median(std::vector<T>* v) {
  const size_t n = v->size();
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  auto mid = v->begin() + n / 2;
  std::nth_element(v->begin(), mid, v->end());
  const double upper = *mid;
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(v->begin(), mid);
  return 0.5 * (lower + upper);
}

}  // namespace

double MedianInPlace(std::vector<float>* v) { return Median(v); }
double MedianInPlace(std::vector<double>* v) { return Median(v); }

double Nmad(std::vector<float> e) {
  if (e.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double med = MedianInPlace(&e);
  for (float& x : e) x = static_cast<float>(std::abs(x - med));
  return 1.4826 * MedianInPlace(&e);
}

}  // namespace dimkit
