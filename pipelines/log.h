// Where a pipeline reports while it runs. `out` takes the lines a user reads as the command's
// account of its work (one per image, pair or stage, as each completes); `err` takes warnings and
// notes. Either may be null (a library caller that wants only the Result). Progress bars are
// not here: they go through core/progress.h.
#pragma once

#include <ostream>
#include <string>

namespace dimkit::pipelines {

class Log {
 public:
  Log() = default;
  Log(std::ostream* out, std::ostream* err) : out_(out), err_(err) {}
  std::ostream& Out() const { return out_ ? *out_ : Null(); }
  std::ostream& Err() const { return err_ ? *err_ : Null(); }
  std::ostream* ErrStream() const { return err_; }

 private:
  static std::ostream& Null();
  std::ostream* out_ = nullptr;
  std::ostream* err_ = nullptr;
};

// A fixed-point figure ("12.3"), as the pipelines print them.
std::string Fixed(double v, int digits);

}  // namespace dimkit::pipelines
