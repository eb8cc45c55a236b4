#include "apps/stages.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>

#include "apps/commands.h"
#include "core/error.h"
#include "io/atomic_file.h"

namespace dimkit::apps {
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

std::string Fixed(double v, int d) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(d) << v;
  return s.str();
}

Stages::Stages(const fs::path& dir, std::ostream& out) : dir_(dir), out_(out) {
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
  args.insert(args.begin(), "dimkit");
  args.insert(args.begin() + 1, "--quiet");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream so, se;
  const auto t0 = std::chrono::steady_clock::now();
  const int code = RunDimkit(static_cast<int>(argv.size()), argv.data(), so, se);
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

}  // namespace dimkit::apps
