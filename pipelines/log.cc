#include "pipelines/log.h"

#include <iomanip>
#include <sstream>
#include <streambuf>

namespace dimkit::pipelines {
namespace {

class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return c; }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

}  // namespace

std::ostream& Log::Null() {
  static NullBuffer buffer;
  static std::ostream stream(&buffer);
  return stream;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace dimkit::pipelines
