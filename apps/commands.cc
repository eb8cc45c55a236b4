#include "apps/commands.h"

#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include "core/error.h"
#include "core/progress.h"
#include "io/atomic_file.h"

namespace dimkit::apps {

const std::vector<CommandSpec>& Commands() {
  static const std::vector<CommandSpec> kCommands = {
      {"synth", "generate a synthetic scene with exact truth", SetupSynth},
      {"coregister", "GCP bundle co-registration of images to the Lidar", SetupCoregister},
      {"gt", "ground-truth depth maps from Lidar", SetupGt},
      {"match", "multi-view depth (or height) map of a reference image", SetupMatch},
      {"stereo", "disparity map of a rectified pair", SetupStereo},
      {"fuse", "late fusion: pairwise two-view depth maps of a reference, fused", SetupFuse},
      {"export-pairs", "epipolar training pairs with disparity GT and occlusion masks", SetupExportPairs},
      {"convert", "point cloud to LAS 1.4 (decompresses LAZ) or PLY/PCD/XYZ", SetupConvert},
      {"import", "a scene from COLMAP or MicMac orientations", SetupImport},
      {"mosaic", "join the tiles of dimkit match --tile into one raster", SetupMosaic},
      {"workflow", "a Snakemake workflow of the stages for a block (local or Slurm)", SetupWorkflow},
      {"eval", "metrics of one prediction against ground truth", SetupEval},
      {"report", "compare many eval runs in one report (HTML, Markdown, CSV)", SetupReport},
      {"info", "describe a scene, point cloud, raster or camera file", SetupInfo},
      {"demo", "the whole pipeline on the embedded sample", SetupDemo},
  };
  return kCommands;
}

int RunDimkit(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"dimkit: ground truth, dense matching and evaluation for aerial and satellite "
               "imagery"};
  app.name("dimkit");
  app.require_subcommand(1);
  app.set_version_flag("--version", "dimkit 0.1.0");
  bool quiet = false;
  int threads = 0;
  app.add_flag("--quiet,-q", quiet, "no progress output on stderr")->configurable(false);
  app.add_option("--threads", threads, "worker threads at most (0 = every core); what a scheduler grants a job");
  for (const CommandSpec& c : Commands()) {
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    // Accepted before or after the subcommand: `dimkit --quiet gt ...` or `dimkit gt ... --quiet`.
    sub->add_flag("--quiet,-q", quiet, "no progress output on stderr");
    sub->add_option("--threads", threads, "worker threads at most (0 = every core)");
    c.setup(sub, &out, &err);
  }
  // TBB runs every parallel loop of dimkit: one limit covers them all, for as long as the command.
  std::unique_ptr<tbb::global_control> limit;
  app.parse_complete_callback([&] {
    Progress::SetQuiet(quiet);
    if (threads < 0) throw CLI::ValidationError("--threads", "expected 0 (every core) or a positive count");
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    out << "dimkit 0.1.0\n";
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // Subcommand help: CLI11 raises CallForHelp from within the sub-app, handled above; any other
    // parse error is bad usage.
    err << "dimkit: " << e.what() << "\n";
    err << "run 'dimkit --help' or 'dimkit <command> --help' for usage\n";
    return kExitBadInput;
  } catch (const InputError& e) {
    err << "dimkit: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    err << "dimkit: error: " << e.what() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace dimkit::apps
