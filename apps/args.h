// What each subcommand takes: its XxxArgs, which is the pipeline's XxxOptions (pipelines/*.h),
// whose defaults are the command line's: nothing here restates a library default. The flag
// declarations AddXxxFlags (apps/<name>_flags.cc, light: no heavy library) bind flags to its
// fields; the work RunXxx (apps/commands.cc) calls the pipeline and prints its Brief(). The table
// of commands is apps/command_list.h.
#pragma once

#include <iosfwd>

#include "pipelines/convert.h"
#include "pipelines/coregister.h"
#include "pipelines/demo.h"
#include "pipelines/dsm.h"
#include "pipelines/eval.h"
#include "pipelines/export_pairs.h"
#include "pipelines/fuse.h"
#include "pipelines/gt.h"
#include "pipelines/import.h"
#include "pipelines/info.h"
#include "pipelines/match.h"
#include "pipelines/mosaic.h"
#include "pipelines/report.h"
#include "pipelines/stereo.h"
#include "pipelines/synth.h"
#include "pipelines/workflow.h"

namespace CLI {
class App;
}

namespace dimkit::apps {

using SynthArgs = pipelines::SynthOptions;
using CoregisterArgs = pipelines::CoregisterOptions;
using GtArgs = pipelines::GtOptions;
using MatchArgs = pipelines::MatchOptions;
using StereoArgs = pipelines::StereoOptions;
using FuseArgs = pipelines::FuseOptions;
using ExportPairsArgs = pipelines::ExportPairsOptions;
using ConvertArgs = pipelines::ConvertOptions;
using ImportArgs = pipelines::ImportOptions;
using MosaicArgs = pipelines::MosaicOptions;
using DsmArgs = pipelines::DsmOptions;
using WorkflowArgs = pipelines::WorkflowOptions;
using EvalArgs = pipelines::EvalOptions;
using ReportArgs = pipelines::ReportOptions;
using InfoArgs = pipelines::InfoOptions;
using DemoArgs = pipelines::DemoOptions;

#define DIMKIT_COMMAND(name, Type, summary)          \
  void Add##Type##Flags(CLI::App* sub, Type##Args* a); \
  void Run##Type(const Type##Args& a, std::ostream& out, std::ostream& err);
#include "apps/command_list.h"
#undef DIMKIT_COMMAND

}  // namespace dimkit::apps
