#include "core/parse.h"

#include <algorithm>
#include <charconv>

#include "core/error.h"

namespace dimkit {

std::vector<int> ParseInts(const std::string& s, size_t count, const std::string& flag, const char* form) {
  std::vector<int> v;
  for (size_t start = 0; start <= s.size();) {
    const size_t comma = std::min(s.find(',', start), s.size());
    const std::string item = s.substr(start, comma - start);
    int x = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), x);
    DIMKIT_REQUIRE(!item.empty() && ec == std::errc() && end == item.data() + item.size(), flag, ": expected ", form,
                   " (integers), got '", s, "'");
    v.push_back(x);
    start = comma + 1;
  }
  DIMKIT_REQUIRE(v.size() == count, flag, ": expected ", form, " (", count, " integers), got '", s, "'");
  return v;
}

}  // namespace dimkit
