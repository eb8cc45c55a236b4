// The Snakefile `dimkit workflow` writes: pipelines/workflow.smk, embedded at build time
// (pipelines/CMakeLists.txt). It is fixed text: everything that varies is in config.yaml.
#pragma once

namespace dimkit::pipelines {

extern const char* const kWorkflowSnakefile;

}  // namespace dimkit::pipelines
