// The Snakefile `dimkit workflow` writes: apps/workflow.smk, embedded at build time
// (apps/CMakeLists.txt). It is fixed text: everything that varies is in config.yaml.
#pragma once

namespace dimkit::apps {

extern const char* const kWorkflowSnakefile;

}  // namespace dimkit::apps
