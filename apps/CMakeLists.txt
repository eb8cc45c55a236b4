# The subcommands live in a library so that tests call them in-process.
dimkit_add_library(dimkit_apps
  SRCS
    commands.cc
    coregister_command.cc
    demo_command.cc
    eval_command.cc
    export_pairs_command.cc
    convert_command.cc
    import_command.cc
    mosaic_command.cc
    workflow_command.cc
    fuse_command.cc
    gt_command.cc
    gt_report.cc
    info_command.cc
    match_command.cc
    match_common.cc
    report_command.cc
    stereo_command.cc
    synth_command.cc
  PUBLIC_DEPS
    dimkit_core
    dimkit_io
    dimkit_sim
    dimkit_eval
    dimkit_gt
    dimkit_matching
    CLI11::CLI11
    nlohmann_json::nlohmann_json
    TBB::tbb
)

add_executable(dimkit main.cc)
dimkit_target_defaults(dimkit)
target_link_libraries(dimkit PRIVATE dimkit_apps)
target_compile_definitions(dimkit_apps PRIVATE DIMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
