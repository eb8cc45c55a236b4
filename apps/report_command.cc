// dimkit report --out DIR RUN.json...
#include <filesystem>

#include "apps/args.h"
#include "apps/path_checks.h"
#include "core/error.h"
#include "eval/report.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace fs = std::filesystem;

void RunReport(const ReportArgs& a, std::ostream& out, std::ostream& /*err*/) {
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
    const eval::ReportFiles files = eval::BuildReport(
        runs, a.options, [px](const std::string& p) { return io::PngThumbnail(p, px); });
    const fs::path dir(a.out);
    // The three files together or not at all.
    io::OutputSet outputs;
    io::WriteTextFile(outputs.File((dir / "report.html").string()), files.html);
    io::WriteTextFile(outputs.File((dir / "report.md").string()), files.markdown);
    io::WriteTextFile(outputs.File((dir / "results.csv").string()), files.csv);
    outputs.Commit();
    out << "report: " << runs.size() << " runs -> " << (dir / "report.html").string() << "\n"
         << files.markdown;
}

}  // namespace dimkit::apps
