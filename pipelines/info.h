// dimkit info PATH [--json]: what a file holds, computed from its content (cli.md "Inspection").
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipelines/log.h"

namespace dimkit::pipelines {

struct InfoOptions {
  std::vector<std::string> paths;  // one file or folder of tiles, or several tiles
  bool json = false;               // Brief() prints the JSON instead of the text form
  void Check() const;
  nlohmann::json ToJson() const { return {{"paths", paths}, {"json", json}}; }
};

struct InfoResult {
  nlohmann::json description;  // io/describe.h's account, with "path"
  bool as_json = false;
  std::string Brief() const;   // the text form (indented keys, a line per record), or the JSON
  nlohmann::json ToJson() const { return description; }
};

InfoResult RunInfo(const InfoOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
