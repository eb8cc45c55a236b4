# The command line in three parts:
# - dimkit_cli: every subcommand's flags and the parser, light (CLI11, the option structs'
#   headers, core/error): what `dimkit --help` and `--version` need, and nothing more;
# - dimkit_apps: the commands' work (RunXxx: each calls its pipeline, pipelines/) and RunDimkit,
#   the whole command line in-process, which tests, benchmarks and the demo link;
# - libdimkit_commands.so, dimkit_apps as a module the dimkit binary loads on its first command.
dimkit_add_library(dimkit_cli
  SRCS
    cli.cc
    flag_util.cc
    convert_flags.cc
    coregister_flags.cc
    demo_flags.cc
    dsm_flags.cc
    eval_flags.cc
    export_pairs_flags.cc
    fuse_flags.cc
    gt_flags.cc
    import_flags.cc
    info_flags.cc
    match_flags.cc
    mosaic_flags.cc
    report_flags.cc
    stereo_flags.cc
    synth_flags.cc
    workflow_flags.cc
  PUBLIC_DEPS
    dimkit_core
    CLI11::CLI11
    nlohmann_json::nlohmann_json
    Eigen3::Eigen
  PRIVATE_DEPS
    # Only their light objects are pulled in (option parsers and names).
    dimkit_matching
    dimkit_gt
)

dimkit_add_library(dimkit_apps
  SRCS
    commands.cc
    run_commands.cc
  PUBLIC_DEPS
    dimkit_cli
    dimkit_pipelines
    dimkit_core
    dimkit_io
    CLI11::CLI11
    nlohmann_json::nlohmann_json
    TBB::tbb
)

# The work as a module: only its entry point is exported, so that its copies of dimkit's code
# bind to themselves and nothing of the binary's interposes.
add_library(dimkit_commands MODULE module_entry.cc)
dimkit_target_defaults(dimkit_commands)
target_link_libraries(dimkit_commands PRIVATE dimkit_apps)
target_link_options(dimkit_commands PRIVATE
  "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/module_exports.map" -Wl,--as-needed)
set_target_properties(dimkit_commands PROPERTIES
  PREFIX "lib" OUTPUT_NAME dimkit_commands
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
  LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/module_exports.map")

add_executable(dimkit main.cc)
dimkit_target_defaults(dimkit)
target_link_libraries(dimkit PRIVATE dimkit_cli ${CMAKE_DL_LIBS})
# Only what the light part references stays a dependency of the binary.
target_link_options(dimkit PRIVATE -Wl,--as-needed)
add_dependencies(dimkit dimkit_commands)
