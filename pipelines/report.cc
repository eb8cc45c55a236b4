#include "pipelines/report.h"

#include <filesystem>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;

void ReportOptions::Check() const {
  DIMKIT_REQUIRE(!out.empty(), "--out: required (the report's folder)");
  DIMKIT_REQUIRE(!runs.empty(), "report: expected at least one eval JSON");
  options.Check();
}

ReportResult RunReport(const ReportOptions& a, const Log& /*log*/) {
  a.Check();
  {
    NamedPaths inputs;
    for (const std::string& p : a.runs) inputs.emplace_back("run " + p, p);
    CheckOutputPaths(inputs, {{"--out", (fs::path(a.out) / "report.html").string()},
                              {"--out", (fs::path(a.out) / "report.md").string()},
                              {"--out", (fs::path(a.out) / "results.csv").string()}});
  }
  std::vector<eval::ReportRun> runs;
  for (const std::string& path : a.runs) {
    eval::ReportRun r{path, io::ReadJsonFile(path)};
    eval::CheckEvalJson(r.eval, path);
    runs.push_back(std::move(r));
  }
  const int px = a.options.thumbnail_px;
  const eval::ReportFiles files =
      eval::BuildReport(runs, a.options, [px](const std::string& p) { return io::PngThumbnail(p, px); });
  const fs::path dir(a.out);
  // The three files together or not at all.
  io::OutputSet outputs;
  io::WriteTextFile(outputs.File((dir / "report.html").string()), files.html);
  io::WriteTextFile(outputs.File((dir / "report.md").string()), files.markdown);
  io::WriteTextFile(outputs.File((dir / "results.csv").string()), files.csv);
  outputs.Commit();
  return {(dir / "report.html").string(), runs.size(), files.markdown};
}

}  // namespace dimkit::pipelines
