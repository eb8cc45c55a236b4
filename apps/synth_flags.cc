// dimkit synth --out DIR [--config FILE.json] [--seed N]: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddSynthFlags(CLI::App* sub, SynthArgs* a) {
  sub->add_option("--out", a->out, "output folder (created; a previous synth output is replaced)")->required();
  sub->add_option("--config", a->config, "JSON configuration (any subset of the options; see docs/synth.md)");
  sub->add_option("--seed", a->seed, "random seed (overrides the configuration's)")->check(CLI::NonNegativeNumber);
  sub->footer("Examples:\n"
              "  dimkit synth --out scene                       # the default aerial block\n"
              "  dimkit synth --out tiny --config data-samples/tiny.json --seed 7");
}

}  // namespace dimkit::apps
