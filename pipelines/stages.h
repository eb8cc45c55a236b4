// Stages of a run through the command table (a CommandRunner: apps gives RunDimkit), as the demo
// runs them: one terse
// line per group of stages with its time, each stage's own output in DIR/logs/, and every command
// line in DIR/commands.sh, so that any stage can be rerun by hand.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace dimkit::pipelines {

// Runs one dimkit command line (without "dimkit") in this process, its output on `out` and
// `err`; returns its exit code (0 = done, 2 = bad input, ...).
using CommandRunner =
    std::function<int(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)>;

class Stages {
 public:
  Stages(const std::filesystem::path& dir, CommandRunner run, std::ostream& out);
  ~Stages();  // writes DIR/commands.sh
  // Runs `args` (a command line without "dimkit"); Error naming the stage and its log when it
  // fails. `group` names the line (stages of one kind share a group and a total time).
  void Run(const std::string& group, const std::string& name, std::vector<std::string> args);
  // Prints the group's line once all its stages ran.
  void Done(const std::string& group, const std::string& what);
  void Skip(const std::string& what, const std::string& why);
  const std::vector<std::string>& Order() const { return order_; }
  double Seconds(const std::string& g) const { return seconds_.at(g); }
  const std::vector<std::string>& Skipped() const { return skipped_; }

 private:
  std::filesystem::path dir_;
  CommandRunner run_;
  std::ostream& out_;
  std::ostringstream commands_;
  std::map<std::string, double> seconds_;
  std::vector<std::string> order_, skipped_;
};

}  // namespace dimkit::pipelines
