#include "core/error.h"

namespace dimkit::internal {

void ThrowCheckFailure(const char* file, int line, const char* expr,
                       const std::string& message) {
  std::string what = StrCat(file, ":", line, ": internal check failed: ", expr);
  if (!message.empty()) what += " (" + message + ")";
  throw std::logic_error(what);
}

}  // namespace dimkit::internal
