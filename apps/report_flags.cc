// dimkit report --out DIR RUN.json...: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddReportFlags(CLI::App* sub, ReportArgs* a) {
  sub->add_option("--out", a->out, "output folder: report.html, report.md, results.csv")->required();
  sub->add_option("RUN.json", a->runs, "eval results (dimkit eval --json)")->required();
  sub->add_option("--title", a->options.title, "report title")->capture_default_str();
  sub->add_option("--group-by", a->options.group_by, "tag to group rows by (default: 'views' when all runs have it)");
  sub->add_option("--thumbnail", a->options.thumbnail_px, "largest side of thumbnails, pixels")->capture_default_str();
  sub->footer("Example:\n  dimkit report --out report runs/*.json --group-by views");
}

}  // namespace dimkit::apps
