// Each command's work: its pipeline called with the parsed options, the lines it reports as it
// goes on `out` (warnings and notes on `err`), then its Brief(). Nothing else belongs here: a
// recipe, a default or a check is the pipeline's (pipelines/).
#include <algorithm>
#include <ostream>

#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/commands.h"
#include "core/error.h"

namespace dimkit::apps {

void RunSynth(const SynthArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunSynth(a, {&out, &err}).Brief();
}
void RunCoregister(const CoregisterArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunCoregister(a, {&out, &err}).Brief();
}
void RunGt(const GtArgs& a, std::ostream& out, std::ostream& err) { out << pipelines::RunGt(a, {&out, &err}).Brief(); }
void RunMatch(const MatchArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunMatch(a, {&out, &err}).Brief();
}
void RunStereo(const StereoArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunStereo(a, {&out, &err}).Brief();
}
void RunFuse(const FuseArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunFuse(a, {&out, &err}).Brief();
}
void RunExportPairs(const ExportPairsArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunExportPairs(a, {&out, &err}).Brief();
}
void RunConvert(const ConvertArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunConvert(a, {&out, &err}).Brief();
}
void RunImport(const ImportArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunImport(a, {&out, &err}).Brief();
}
void RunMosaic(const MosaicArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunMosaic(a, {&out, &err}).Brief();
}
void RunDsm(const DsmArgs& a, std::ostream& out, std::ostream& err) { out << pipelines::RunDsm(a, {&out, &err}).Brief(); }
void RunEval(const EvalArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunEval(a, {&out, &err}).Brief();
}
void RunReport(const ReportArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunReport(a, {&out, &err}).Brief();
}
void RunInfo(const InfoArgs& a, std::ostream& out, std::ostream& err) {
  out << pipelines::RunInfo(a, {&out, &err}).Brief();
}

// The workflow checks its --match-args as `dimkit match` parses them: with the match flags.
void RunWorkflow(const WorkflowArgs& a, std::ostream& out, std::ostream& err) {
  const pipelines::MatchArgsParser parse = [](std::vector<std::string> words) {
    CLI::App app{"match"};
    MatchArgs m;
    AddMatchFlags(&app, &m);
    std::reverse(words.begin(), words.end());  // CLI11 takes the words last first
    try {
      app.parse(words);
    } catch (const CLI::ParseError& e) {
      throw InputError(e.what());
    }
    return m;
  };
  out << pipelines::RunWorkflow(a, parse, {&out, &err}).Brief();
}

// The demo runs every stage through this same command table, so that commands.sh reruns each.
void RunDemo(const DemoArgs& a, std::ostream& out, std::ostream& err) {
  const pipelines::CommandRunner run = [](const std::vector<std::string>& args, std::ostream& o, std::ostream& e) {
    std::vector<const char*> argv = {"dimkit"};
    for (const std::string& s : args) argv.push_back(s.c_str());
    return RunDimkit(static_cast<int>(argv.size()), argv.data(), o, e);
  };
  out << pipelines::RunDemo(a, run, {&out, &err}).Brief();
}

}  // namespace dimkit::apps
