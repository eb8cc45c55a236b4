// Comparison reports of many eval runs: the table of the seed paper (rows = runs, columns =
// mu, sigma, NMAD, D_x, completeness; grouped by a tag; best value per column in bold), the
// cumulative error curves of all runs on one plot, error histograms, and thumbnails.
// Output is deterministic for the same inputs (no timestamps), so reports can be diffed.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dimkit::eval {

// A section of free text and an optional table, placed after the main table (the demo's
// comparisons: each ordering the paper claims, stated with its numbers; timings per stage).
struct ReportSection {
  std::string title;
  std::vector<std::string> paragraphs;           // plain text
  std::vector<std::string> header;               // table columns (none = no table)
  std::vector<std::vector<std::string>> rows;
};

struct ReportOptions {
  std::string title = "dimkit evaluation report";
  std::vector<ReportSection> sections;
  std::string group_by;  // tag to group rows by; empty = "views" when every run has it, else none
  int thumbnail_px = 320;
  void Check() const;
};

struct ReportRun {
  std::string source;   // file it came from (messages, CSV)
  nlohmann::json eval;  // a `dimkit eval --json` document
};

struct ReportFiles {
  std::string html, markdown, csv;
};

// Validates a JSON document as an eval result; InputError naming `source` otherwise.
void CheckEvalJson(const nlohmann::json& j, const std::string& source);

// `load_png(path)` returns PNG bytes for a thumbnail (or throws); it is only called for the
// error maps and hillshades the runs name.
ReportFiles BuildReport(const std::vector<ReportRun>& runs, const ReportOptions& options,
                        const std::function<std::string(const std::string&)>& load_png);

std::string Base64(const std::string& bytes);

}  // namespace dimkit::eval
