# libFuzzer targets (-DDIMKIT_FUZZ=ON with clang; scripts/fuzz configures build-san and runs
# them). Each also replays its seeds (tests/fuzz/seeds/NAME) and the inputs that once failed
# (tests/fuzz/corpus/NAME) as a ctest of the sanitizer build, labelled "sanitized".
function(dimkit_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS;DEFS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  dimkit_target_defaults(${name})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFS})
  add_dependencies(dimkit_sanitized ${name})
  set(_dirs "")
  foreach(_d seeds corpus)
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${_d}/${name}")
      list(APPEND _dirs "${CMAKE_CURRENT_SOURCE_DIR}/${_d}/${name}")
    endif()
  endforeach()
  if(_dirs)
    # -runs=0: run the given inputs once each, no mutation.
    add_test(NAME fuzz_${name}_inputs COMMAND ${name} -runs=0 -rss_limit_mb=2048 -malloc_limit_mb=1024 ${_dirs})
    set_tests_properties(fuzz_${name}_inputs PROPERTIES LABELS sanitized TIMEOUT 300
                         ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
endfunction()

dimkit_add_fuzzer(las_fuzz SRCS las_fuzz.cc DEPS dimkit_io)
dimkit_add_fuzzer(ply_fuzz SRCS cloud_fuzz.cc DEPS dimkit_io DEFS DIMKIT_FUZZ_EXT=".ply")
dimkit_add_fuzzer(pcd_fuzz SRCS cloud_fuzz.cc DEPS dimkit_io DEFS DIMKIT_FUZZ_EXT=".pcd")
dimkit_add_fuzzer(xyz_fuzz SRCS cloud_fuzz.cc DEPS dimkit_io DEFS DIMKIT_FUZZ_EXT=".xyz")
dimkit_add_fuzzer(colmap_text_fuzz SRCS colmap_fuzz.cc DEPS dimkit_io DEFS DIMKIT_FUZZ_COLMAP_TEXT)
dimkit_add_fuzzer(colmap_binary_fuzz SRCS colmap_fuzz.cc DEPS dimkit_io)
dimkit_add_fuzzer(micmac_fuzz SRCS micmac_fuzz.cc DEPS dimkit_io)
dimkit_add_fuzzer(metashape_fuzz SRCS metashape_fuzz.cc DEPS dimkit_io)
dimkit_add_fuzzer(scene_fuzz SRCS scene_fuzz.cc DEPS dimkit_io DEFS DIMKIT_FUZZ_SCENE)
dimkit_add_fuzzer(camera_fuzz SRCS scene_fuzz.cc DEPS dimkit_io)

# A new folder of seeds or findings re-runs the configuration (a folder's time changes with its
# entries), so that its ctest replays it.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/seeds"
             "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
