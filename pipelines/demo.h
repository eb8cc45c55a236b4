// dimkit demo [--out DIR] [--quick]: the whole toolkit on the embedded sample, stage by stage,
// through the same command table users call (a CommandRunner), so that DIR/commands.sh reruns
// any stage by hand: GT before and after co-registration, multi-view matching with 2-5 views
// (NCC and the shipped learned model, epipolar and homography priors), the late-fusion
// baseline, eval of every run, DSMs against the Lidar's, and the paper-style report.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "pipelines/log.h"
#include "pipelines/stages.h"

namespace dimkit::pipelines {

struct DemoOptions {
  std::string out = "dimkit-demo";
  std::string scene;  // default: the embedded sample (data-samples/default), else one synthesised
  std::string model;  // default: the shipped dimkit-small
  bool quick = false;  // 2-3 views, NCC and the learned cosine only
  void Check() const;
  nlohmann::json ToJson() const { return {{"out", out}, {"scene", scene}, {"model", model}, {"quick", quick}}; }
};

struct DemoResult {
  std::string report, gt_report, commands;  // report.html of the runs and of the GT; commands.sh
  double seconds = 0;
  std::string Brief() const;
  nlohmann::json ToJson() const {
    return {{"report", report}, {"gt_report", gt_report}, {"commands", commands}, {"seconds", seconds}};
  }
};

// The stages' lines go to log.Out() as each group completes.
DemoResult RunDemo(const DemoOptions& options, const CommandRunner& run, const Log& log = {});

}  // namespace dimkit::pipelines
