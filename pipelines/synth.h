// dimkit synth: a synthetic scene with exact truth (sim/), written whole under one folder.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "pipelines/log.h"

namespace dimkit::pipelines {

struct SynthOptions {
  std::string out;                // the scene's folder (scene.json, images/, truth/...)
  std::string config;             // a sim::SynthOptions JSON file; "" = the default scene
  std::optional<uint64_t> seed;   // overrides the configuration's
  void Check() const;
  nlohmann::json ToJson() const;
};

struct SynthResult {
  std::string manifest;  // DIR/scene.json
  size_t views = 0, lidar_points = 0, gcps = 0;
  int buildings = 0;
  double seconds = 0;
  std::string Brief() const;
  nlohmann::json ToJson() const;
};

SynthResult RunSynth(const SynthOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
