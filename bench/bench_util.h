// What every benchmark here reports with: the median of several runs (the machine is shared
// and noisy, so one run says little).
#pragma once

#include <algorithm>
#include <vector>

namespace dimkit::bench {

// The upper median of the runs (the middle one for an odd count, as the benches use).
inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace dimkit::bench
