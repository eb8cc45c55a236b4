// dimkit report --out DIR RUN.json...
#include <filesystem>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "core/error.h"
#include "eval/report.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace fs = std::filesystem;

void SetupReport(CLI::App* sub, std::ostream* out, std::ostream* /*err*/) {
  struct Args {
    std::string out;
    std::vector<std::string> runs;
    eval::ReportOptions options;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--out", a->out, "output folder: report.html, report.md, results.csv")->required();
  sub->add_option("RUN.json", a->runs, "eval results (dimkit eval --json)")->required();
  sub->add_option("--title", a->options.title, "report title")->capture_default_str();
  sub->add_option("--group-by", a->options.group_by, "tag to group rows by (default: 'views' when all runs have it)");
  sub->add_option("--thumbnail", a->options.thumbnail_px, "largest side of thumbnails, pixels")->capture_default_str();
  sub->footer("Example:\n  dimkit report --out report runs/*.json --group-by views");
  sub->callback([a, out] {
    std::vector<eval::ReportRun> runs;
    for (const std::string& path : a->runs) {
      eval::ReportRun r{path, io::ReadJsonFile(path)};
      eval::CheckEvalJson(r.eval, path);
      runs.push_back(std::move(r));
    }
    const int px = a->options.thumbnail_px;
    const eval::ReportFiles files = eval::BuildReport(
        runs, a->options, [px](const std::string& p) { return io::PngThumbnail(p, px); });
    const fs::path dir(a->out);
    io::WriteTextFile((dir / "report.html").string(), files.html);
    io::WriteTextFile((dir / "report.md").string(), files.markdown);
    io::WriteTextFile((dir / "results.csv").string(), files.csv);
    *out << "report: " << runs.size() << " runs -> " << (dir / "report.html").string() << "\n"
         << files.markdown;
  });
}

}  // namespace dimkit::apps
