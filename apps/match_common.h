// What `dimkit match` and `dimkit stereo` share: the matcher's flags, the memory guard, the
// per-level progress lines and the sidecar's level table.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "matching/learned.h"
#include "matching/options.h"
#include "core/raster.h"
#include "core/camera.h"
#include "core/scene.h"
#include "matching/views.h"
#include "matching/pyramid.h"

namespace CLI {
class App;
}

namespace dimkit::apps {

// Flags of MatchOptions (similarity, SGM, pyramid); `aggregation` receives --aggregation's text.
void AddMatcherFlags(CLI::App* sub, matching::MatchOptions* o, std::string* aggregation,
                     int* window);
// --similarity, --model, --learned-from-level (the same in match and stereo).
void AddSimilarityFlags(CLI::App* sub, std::string* similarity, std::string* model, int* learned_from);


// "MIN,MAX" of a flag; InputError naming the flag otherwise.
std::pair<double, double> ParseMinMax(const std::string& s, const std::string& flag);

// "A,B,..." of exactly `count` integers; InputError naming the flag and `form` ("W,H") otherwise.
std::vector<int> ParseInts(const std::string& s, size_t count, const std::string& flag, const char* form);

// Applies --window and --aggregation to the options and checks them.
void FinishMatcherOptions(matching::MatchOptions* o, const std::string& aggregation, int window);

// Physical memory of this machine, bytes.
int64_t TotalRamBytes();
// --max-memory (GB, 0 = 80 % of RAM) against an estimate: InputError with both figures.
void CheckMemory(int64_t estimate, double max_memory_gb, const std::string& what);

// A line per level on `err` when progress is on (a terminal), for the user watching.
matching::LevelCallback LevelPrinter(std::ostream* err, const std::string& command);

nlohmann::json LevelsJson(const matching::MatchResult& r);

std::vector<std::string> SplitIds(const std::string& s);  // gt_command.cc

// What `match` and `fuse` resolve before any heavy work: the scene, every camera (each checked
// against its image's size), the value range (--depth-range, else the Lidar's robust box, else
// SIFT matches) and the queries (--views, all of which must overlap, else chosen by overlap and
// B/H). InputError naming the flag or file otherwise.
struct MatchInputs {
  Scene scene;
  int ref = -1;
  std::vector<std::unique_ptr<Camera>> cams;  // every image of the scene
  std::pair<double, double> range;
  std::string range_source;
  double mid = 0;                // harmonic mean depth (or mean height) of the range
  std::vector<int> chosen;       // query image indices
  nlohmann::json views_json;     // every candidate, with why it was not chosen
};
MatchInputs PrepareMatch(const std::string& scene_path, const std::string& ref_id, const std::string& views,
                         const std::string& depth_range, const matching::ViewSelectionOptions& selection);

// --similarity ncc | cosine | mlp with --model model.json: nullopt for ncc (the matcher's
// default), else the learned setup, the model checked against its model.json before any work
// (matching::MakeLearnedFactory makes the factory). *model_json receives what the sidecar records.
std::optional<matching::LearnedSetup> LoadSimilarity(const std::string& similarity,
                                                     const std::string& model, int learned_from_scale,
                                                     const matching::NccOptions& ncc,
                                                     double* feature_seconds, nlohmann::json* model_json);

}  // namespace dimkit::apps
