// dimkit convert IN OUT: any point cloud dimkit reads, written as LAS 1.4 (or PLY, PCD, XYZ by
// OUT's extension). LAS and LAZ input keep their point format and every record byte for byte,
// so this is also how users decompress LAZ.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipelines/log.h"

namespace dimkit::pipelines {

struct ConvertOptions {
  std::string in, out;
  void Check() const;
  nlohmann::json ToJson() const { return {{"in", in}, {"out", out}}; }
};

struct ConvertResult {
  std::string out;
  uint64_t points = 0;
  bool las14 = false;        // kept records byte for byte (LAS / LAZ to LAS)
  int point_format = 0;      // with las14
  int vlrs_kept = 0;         // with las14
  std::vector<std::string> dropped;
  bool las_out = false;      // a LAS written from another format (point format 6)
  std::string Brief() const;
  nlohmann::json ToJson() const;
};

ConvertResult RunConvert(const ConvertOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
