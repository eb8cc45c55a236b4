// What every benchmark here reports with: the median of several runs (the machine is shared
// and noisy, so one run says little).
#pragma once

#include <algorithm>
#include <map>
#include <string>
#include <vector>

namespace dimkit::bench {

// The upper median of the runs (the middle one for an odd count, as the benches use).
inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// key=value arguments from argv[first] on (the benches' settings); others are ignored.
inline std::map<std::string, std::string> ParseFlags(int argc, char** argv, int first) {
  std::map<std::string, std::string> flags;
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    const size_t eq = a.find('=');
    if (eq != std::string::npos) flags[a.substr(0, eq)] = a.substr(eq + 1);
  }
  return flags;
}

// "a,b,c" -> {"a", "b", "c"} (the benches' list flags, such as --sims).
inline std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  for (size_t b = 0, e; b <= list.size(); b = e + 1) {
    e = list.find(',', b);
    if (e == std::string::npos) e = list.size();
    if (e > b) out.push_back(list.substr(b, e - b));
  }
  return out;
}

}  // namespace dimkit::bench
