// Flag helpers of the light command line: values in the forms users type (MIN,MAX; id,id;
// X0,Y0,W,H) parsed straight into the library's option fields, the help showing the field's own
// default, and the flag blocks that several commands share, declared once.
#pragma once

#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/parse.h"
#include "core/radiometry.h"
#include "matching/options.h"
#include "matching/views.h"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace dimkit::apps {

// A value as the help shows it (the same digits CLI11 prints for its own defaults).
template <typename T>
std::string DefaultText(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// "MIN,MAX" of a flag; InputError naming the flag otherwise.
std::pair<double, double> ParseMinMax(const std::string& s, const std::string& flag);

// "A,B,..." of exactly `count` integers: ParseInts, core/parse.h.

// "a,b,,c" -> {a, b, c}.
std::vector<std::string> SplitIds(const std::string& s);

// NAME MIN,MAX into two fields (default: their values).
CLI::Option* AddMinMax(CLI::App* sub, const std::string& name, double* lo, double* hi, const std::string& help);
// NAME MIN,MAX, no default (nullopt when not given).
CLI::Option* AddOptionalMinMax(CLI::App* sub, const std::string& name,
                               std::optional<std::pair<double, double>>* range, const std::string& help);
// NAME id,id,...: at least one id when given.
CLI::Option* AddIds(CLI::App* sub, const std::string& name, std::vector<std::string>* ids, const std::string& help);

// The matcher's flags (similarity window, sweep, SGM, pyramid): match, stereo and fuse.
void AddMatcherFlags(CLI::App* sub, matching::MatchOptions* o);
// --similarity, --model, --learned-from-scale: match, stereo and fuse.
void AddSimilarityFlags(CLI::App* sub, matching::SimilarityOptions* o);
// --radiometry auto|type|range:MIN,MAX and --band N: every command that reads images.
void AddRadiometryFlags(CLI::App* sub, RadiometryOptions* o);
// --dem FILE, --dem-geoid FILE (and with `margin`, --dem-margin): the height range (match, fuse)
// or the tie points' height prior (coregister).
void AddDemFlags(CLI::App* sub, std::string* dem, std::string* geoid, double* margin = nullptr);
// --num-views, --bh, --min-overlap: the automatic choice of queries (match and fuse).
void AddViewSelectionFlags(CLI::App* sub, matching::ViewSelectionOptions* o);

}  // namespace dimkit::apps
