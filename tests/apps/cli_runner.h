// Runs the dimkit command line in-process and captures what it prints.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "apps/commands.h"

namespace dimkit::testing {

struct CliResult {
  int code;
  std::string out, err;
};

inline CliResult RunCli(std::vector<std::string> args) {
  args.insert(args.begin(), "dimkit");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = apps::RunDimkit(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

}  // namespace dimkit::testing
