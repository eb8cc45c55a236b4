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
           const std::string& capture = "") {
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
}
}  // namespace

void SetupDemo(CLI::App* sub, std::ostream* out) {
  struct Args {
    std::string out = "dimkit-demo";
    std::string scene;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--out", a->out, "output folder")->capture_default_str();
  sub->add_option("--scene", a->scene,
                  "scene manifest to run on (default: the embedded sample data-samples/default, "
                  "or a freshly generated default scene when that is absent)");
  sub->callback([a, out] {
    fs::create_directories(a->out);
    std::string scene = a->scene;
    if (scene.empty()) {
      const fs::path embedded = fs::path(DIMKIT_SOURCE_DIR) / "data-samples" / "default" / "scene.json";
      if (fs::exists(embedded)) {
        scene = embedded.string();
      } else {
        Stage("synthetic scene", {"synth", "--out", (fs::path(a->out) / "scene").string()}, *out);
        scene = (fs::path(a->out) / "scene" / "scene.json").string();
      }
    }
    const Scene s = io::ReadScene(scene);
    Stage("scene", {"info", scene}, *out);
    if (!s.lidar.empty())
      Stage("lidar", {"info", s.lidar[0], "--json"}, *out,
            (fs::path(a->out) / "lidar_info.json").string());
    *out << "demo: done; outputs in " << fs::absolute(a->out).string() << "\n";
  });
}

}  // namespace dimkit::apps
