# The recipes of the commands, one file each (after COLMAP's controllers/): XxxOptions with
# Check() and ToJson(), XxxResult with Brief() and ToJson(), and RunXxx reading through io/,
# calling the algorithm modules in order and writing through one OutputSet. apps/ binds flags to
# these Options and calls Run; tests, benchmarks and C++ users call them directly.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/workflow.smk" DIMKIT_WORKFLOW_SNAKEFILE)
configure_file(workflow_snakefile.cc.in "${CMAKE_CURRENT_BINARY_DIR}/workflow_snakefile.cc" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/workflow.smk")

dimkit_add_library(dimkit_pipelines
  SRCS
    "${CMAKE_CURRENT_BINARY_DIR}/workflow_snakefile.cc"
    convert.cc
    coregister.cc
    demo.cc
    dsm.cc
    eval.cc
    eval_dsm.cc
    export_pairs.cc
    fuse.cc
    gt.cc
    import.cc
    info.cc
    log.cc
    match.cc
    mosaic.cc
    output_checks.cc
    report.cc
    scene_files.cc
    stages.cc
    stereo.cc
    synth.cc
    workflow.cc
  PUBLIC_DEPS
    dimkit_core
    dimkit_io
    dimkit_sim
    dimkit_eval
    dimkit_gt
    dimkit_matching
    nlohmann_json::nlohmann_json
)
target_compile_definitions(dimkit_pipelines PRIVATE DIMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
