// The pipelines as a C++ API: GT depth of one image from the Lidar, a multi-view match of it,
// and the match scored against that GT, without the command line. Each step is the library
// call `dimkit gt`, `dimkit match` and `dimkit eval` make (pipelines/*.h), with the same
// options, defaults and outputs.
//
//   gt_match_eval SCENE.json REF_ID OUT_DIR
//
// Built and run by the test suite on the embedded sample (tests/CMakeLists.txt,
// docs_example_test), so that it keeps compiling and working as the API changes.
#include <filesystem>
#include <iostream>

#include "core/error.h"
#include "pipelines/eval.h"
#include "pipelines/gt.h"
#include "pipelines/match.h"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  namespace pl = dimkit::pipelines;
  if (argc != 4) {
    std::cerr << "usage: gt_match_eval SCENE.json REF_ID OUT_DIR\n";
    return 2;
  }
  const std::string scene = argv[1], ref = argv[2];
  const fs::path out = argv[3];
  try {
    // 1. GT of the reference from the scene's Lidar (visibility, densification: gt/).
    pl::GtOptions gt;
    gt.scene = scene;
    gt.out = (out / "gt").string();
    gt.images = {ref};
    pl::RunGt(gt);

    // 2. Its depth from two other views, NCC, plane sweep and SGM (matching/).
    pl::MatchOptions match;
    match.scene = scene;
    match.ref = ref;
    match.out = (out / (ref + ".tif")).string();
    match.plan.selection.count = 2;
    const pl::MatchResult m = pl::RunMatch(match);
    std::cout << m.Brief();

    // 3. The match against the GT (eval/): MAE, NMAD, D_x*GSD, completeness.
    pl::EvalOptions eval;
    eval.pred = m.out;
    eval.gt = (out / "gt" / ref / "depth.tif").string();
    eval.options.gsd = 0.08;
    eval.json_out = (out / (ref + ".eval.json")).string();
    const pl::EvalResult e = pl::RunEval(eval);
    std::cout << e.Brief();
    // Every figure is in the result too, as the eval JSON holds it.
    std::cout << "completeness " << e.ToJson()["metrics"]["completeness"] << " %\n";
  } catch (const dimkit::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
