// Parsing of the small lists users type in flags and option strings ("W,H", "x0,y0,w,h"), once:
// the command line (apps/flag_util.h) and the pipelines that take such strings (the workflow's
// --tile) read them alike and say the same thing when they are wrong.
#pragma once

#include <string>
#include <vector>

namespace dimkit {

// "A,B,..." of exactly `count` integers; InputError naming `flag` and `form` ("W,H") otherwise.
std::vector<int> ParseInts(const std::string& s, size_t count, const std::string& flag, const char* form);

}  // namespace dimkit
