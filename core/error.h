// Exception types shared by every dimkit module.
//
// InputError is for anything a user can cause (a bad file, a bad flag, a value out of range);
// the CLI maps it to exit code 2. Error is any other failure (exit code 1). Internal invariants
// use DIMKIT_CHECK, which stays on in release builds: a broken invariant must never turn into a
// silently wrong depth map.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace dimkit {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A problem with user input. The message names the file (or flag), the field and what was
// expected, e.g. "cameras/a.json: field 'fx': expected a positive number, got -3".
class InputError : public Error {
 public:
  using Error::Error;
};

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* file, int line, const char* expr,
                                    const std::string& message);
}  // namespace internal

// Formats a message from stream-style arguments: StrCat("got ", 3, " points").
template <typename... Args>
std::string StrCat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}

}  // namespace dimkit

// Internal invariant, always checked. Throws std::logic_error with file:line.
#define DIMKIT_CHECK(cond)                                                      \
  do {                                                                          \
    if (!(cond)) ::dimkit::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond, ""); \
  } while (0)

#define DIMKIT_CHECK_MSG(cond, ...)                                            \
  do {                                                                         \
    if (!(cond))                                                               \
      ::dimkit::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond,         \
                                            ::dimkit::StrCat(__VA_ARGS__));    \
  } while (0)

// User-input check: throws InputError with the formatted message.
#define DIMKIT_REQUIRE(cond, ...)                                              \
  do {                                                                         \
    if (!(cond)) throw ::dimkit::InputError(::dimkit::StrCat(__VA_ARGS__));    \
  } while (0)
