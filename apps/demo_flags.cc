// dimkit demo [--out DIR] [--quick] [--scene SCENE.json] [--model model.json]: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddDemoFlags(CLI::App* sub, DemoArgs* a) {
  sub->add_option("--out", a->out, "output folder")->capture_default_str();
  sub->add_option("--scene", a->scene,
                  "scene manifest to run on (default: the embedded sample data-samples/default, "
                  "or a freshly generated default scene when that is absent)");
  sub->add_option("--model", a->model, "learned model (default: the shipped data-samples/models/dimkit-small)");
  sub->add_flag("--quick", a->quick, "a first look: 2 and 3 views, NCC, learned cosine and late fusion");
  sub->footer("Example:\n  dimkit demo --out out/demo           # under 5 minutes on 2 cores\n"
              "  dimkit demo --quick --out out/quick   # under 45 s");
}

}  // namespace dimkit::apps
