// dimkit demo [--out DIR]: the whole pipeline on the embedded sample, stage by stage.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "core/error.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace fs = std::filesystem;

namespace {
// Runs one stage through the same command table users call, so the demo exercises the CLI.
void Stage(const std::string& title, std::vector<std::string> args, std::ostream& out,
           std::ostream& err, const std::string& capture = "") {
  out << "demo: " << title << ": dimkit";
  for (const auto& a : args) out << " " << a;
  out << "\n";
  args.insert(args.begin(), "dimkit");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream stage_out, stage_err;
  const int code = RunDimkit(static_cast<int>(argv.size()), argv.data(), stage_out, stage_err);
  if (!capture.empty()) {
    std::ofstream(capture) << stage_out.str();
  } else {
    out << stage_out.str();
  }
  if (code != 0) throw Error(StrCat("demo stage '", title, "' failed: ", stage_err.str()));
  err << stage_err.str();  // a stage's warnings
}
}  // namespace

void SetupDemo(CLI::App* sub, std::ostream* out, std::ostream* err) {
  struct Args {
    std::string out = "dimkit-demo";
    std::string scene;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--out", a->out, "output folder")->capture_default_str();
  sub->add_option("--scene", a->scene,
                  "scene manifest to run on (default: the embedded sample data-samples/default, "
                  "or a freshly generated default scene when that is absent)");
  sub->callback([a, out, err] {
    const fs::path o = fs::absolute(a->out);
    fs::create_directories(o);
    std::string scene = a->scene;
    if (scene.empty()) {
      const fs::path embedded = fs::path(DIMKIT_SOURCE_DIR) / "data-samples" / "default" / "scene.json";
      if (fs::exists(embedded)) {
        scene = embedded.string();
        *out << "demo: using the embedded sample " << scene << "\n";
      } else {
        Stage("1/7 synthetic scene", {"synth", "--out", (o / "scene").string()}, *out, *err);
        scene = (o / "scene" / "scene.json").string();
      }
    }
    const Scene s = io::ReadScene(scene);
    const std::string truth = (fs::path(scene).parent_path() / "truth").string();
    DIMKIT_REQUIRE(fs::exists(truth), scene, ": the demo needs a synthetic scene with its truth/ folder");
    const std::string gsd = StrCat(s.gsd.value_or(0.08));
    Stage("2/7 GT on the given (perturbed) cameras",
          {"gt", scene, "--out", (o / "gt-given").string(), "--report", "--truth", truth}, *out, *err);
    Stage("3/7 co-registration on the GCPs",
          {"coregister", scene, "--out", (o / "corrected" / "scene.json").string(), "--report", (o / "corrected").string()},
          *out, *err);
    Stage("4/7 GT on the corrected cameras",
          {"gt", (o / "corrected" / "scene.json").string(), "--out", (o / "gt-corrected").string(), "--report",
           "--truth", truth}, *out, *err);
    std::vector<std::string> runs;
    for (const char* run : {"given", "corrected"})
      for (const auto& im : s.images) {
        const std::string name = StrCat(run, "_", im.id);
        const std::string json = (o / "eval" / (name + ".json")).string();
        Stage(StrCat("5/7 eval ", name),
              {"eval", "--pred", (o / (std::string("gt-") + run) / im.id / "depth.tif").string(),
               "--gt", (fs::path(truth) / "depth" / (im.id + ".tif")).string(), "--gsd", gsd,
               "--mask", "lidar_seen=" + (fs::path(truth) / "masks" / (im.id + "_lidar_seen.png")).string(),
               "--label", StrCat("GT ", run, " cameras"), "--tag", StrCat("cameras=", run), "--tag", "image=" + im.id,
               "--error-map", (o / "eval" / (name + "_error.png")).string(), "--error-range", "0.5",
               "--json", json},
              *out, *err, (o / "eval" / (name + ".txt")).string());
        runs.push_back(json);
      }
    std::vector<std::string> rep = {"report", "--out", (o / "report").string(), "--group-by", "image",
                                    "--title", "dimkit demo: Lidar GT against exact truth, before and after co-registration"};
    rep.insert(rep.end(), runs.begin(), runs.end());
    Stage("6/7 report", rep, *out, *err, (o / "report" / "stdout.txt").string());
    *out << "demo: 7/7 done. Report: " << (o / "report" / "report.html").string() << "\n"
         << "      GT quality tables: " << (o / "gt-given" / "report.md").string() << ", "
         << (o / "gt-corrected" / "report.md").string() << "\n"
         << "      co-registration: " << (o / "corrected" / "coregister.md").string() << "\n";
  });
}

}  // namespace dimkit::apps
