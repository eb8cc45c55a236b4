#include "pipelines/stages.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>

#include "pipelines/log.h"
#include "core/error.h"
#include "io/atomic_file.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;

namespace {

std::string Quote(const std::string& s) {
  if (s.find_first_of(" '\"$\\") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string SelfPath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("dimkit") : p.string();
}

}  // namespace

Stages::Stages(const fs::path& dir, CommandRunner run, std::ostream& out)
    : dir_(dir), run_(std::move(run)), out_(out) {
  fs::create_directories(dir / "logs");
  commands_ << "#!/usr/bin/env bash\n# Every command `dimkit demo` ran, in order: rerun any of them by hand.\n"
            << "set -euo pipefail\nDIMKIT=${DIMKIT:-" << Quote(SelfPath()) << "}\n";
}

Stages::~Stages() {
  try {
    io::WriteTextFile((dir_ / "commands.sh").string(), commands_.str());
    fs::permissions(dir_ / "commands.sh", fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
  } catch (...) {
  }
}

void Stages::Run(const std::string& group, const std::string& name, std::vector<std::string> args) {
  commands_ << "\"$DIMKIT\"";
  for (const auto& a : args) commands_ << " " << Quote(a);
  commands_ << "\n";
  args.insert(args.begin(), "--quiet");
  std::ostringstream so, se;
  const auto t0 = std::chrono::steady_clock::now();
  const int code = run_(args, so, se);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ofstream(dir_ / "logs" / (name + ".log")) << so.str() << se.str();
  if (code != 0)
    throw Error(StrCat("demo: stage '", name, "' failed (exit ", code, "): ", se.str(), "  log: ",
                       (dir_ / "logs" / (name + ".log")).string()));
  seconds_[group] += s;
  if (std::find(order_.begin(), order_.end(), group) == order_.end()) order_.push_back(group);
}

void Stages::Done(const std::string& group, const std::string& what) {
  out_ << "demo: " << std::left << std::setw(46) << what << std::right << std::setw(8) << Fixed(seconds_[group], 1)
       << " s\n"
       << std::flush;
}

void Stages::Skip(const std::string& what, const std::string& why) {
  out_ << "demo: " << what << ": skipped (" << why << ")\n";
  skipped_.push_back(what + ": " + why);
}

}  // namespace dimkit::pipelines
