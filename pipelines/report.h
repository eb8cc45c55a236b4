// dimkit report --out DIR RUN.json...: many eval runs compared in one report (HTML with plots,
// Markdown, CSV), written together or not at all.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/report.h"
#include "pipelines/log.h"

namespace dimkit::pipelines {

struct ReportOptions {
  std::string out;                // DIR: report.html, report.md, results.csv
  std::vector<std::string> runs;  // eval JSON files
  eval::ReportOptions options;
  void Check() const;
  nlohmann::json ToJson() const { return {{"out", out}, {"runs", runs}, {"title", options.title}}; }
};

struct ReportResult {
  std::string html;      // the report's path
  size_t runs = 0;
  std::string markdown;  // the report's Markdown, which Brief() prints after its line
  std::string Brief() const { return "report: " + std::to_string(runs) + " runs -> " + html + "\n" + markdown; }
  nlohmann::json ToJson() const { return {{"html", html}, {"runs", runs}}; }
};

ReportResult RunReport(const ReportOptions& options, const Log& log = {});

}  // namespace dimkit::pipelines
