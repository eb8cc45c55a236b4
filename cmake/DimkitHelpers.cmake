# Helper functions that declare every dimkit target the same way (after COLMAP's
# COLMAP_ADD_LIBRARY): warnings, sanitizers, include root, sources listed by hand.

if(NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(DIMKIT_CCACHE ccache)
  if(DIMKIT_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${DIMKIT_CCACHE}" CACHE STRING "" FORCE)
    set(CMAKE_C_COMPILER_LAUNCHER "${DIMKIT_CCACHE}" CACHE STRING "" FORCE)
  endif()
endif()

function(dimkit_target_defaults target)
  # -fno-semantic-interposition: position-independent code (for the commands module) compiled
  # as freely as an executable's; nothing in dimkit is interposed.
  target_compile_options(${target} PRIVATE -Wall -Wextra -fno-semantic-interposition)
  target_include_directories(${target} PUBLIC "${PROJECT_SOURCE_DIR}")
  if(DIMKIT_SANITIZERS)
    string(REPLACE ";" "," _san "${DIMKIT_SANITIZERS}")
    # Any undefined behaviour aborts (a report alone would let a test pass).
    target_compile_options(${target} PRIVATE -fsanitize=${_san} -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${target} PUBLIC -fsanitize=${_san})
  endif()
  if(DIMKIT_FUZZ)
    # Coverage feedback for libFuzzer in everything a fuzz target calls (the targets themselves
    # link -fsanitize=fuzzer, tests/fuzz/CMakeLists.txt).
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# dimkit_add_library(NAME SRCS a.cc b.cc PUBLIC_DEPS ... PRIVATE_DEPS ...)
function(dimkit_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SRCS})
  dimkit_target_defaults(${name})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# dimkit_add_test(NAME SRCS a_test.cc DEPS ...): one gtest executable, one ctest entry.
function(dimkit_add_test name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  dimkit_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DIMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DIMKIT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
  # The suites of the readers and core types also run in the sanitizer build (scripts/test):
  # `ctest -L sanitized` there, built by the target dimkit_sanitized. Only those that link no
  # algorithm module, so that the build stays a few minutes.
  set(_light TRUE)
  foreach(_dep IN LISTS ARG_DEPS)
    if(_dep MATCHES "^dimkit_(apps|matching|gt|sim|eval)$")
      set(_light FALSE)
    endif()
  endforeach()
  if(name MATCHES "^(core|io)_" AND _light)
    set_property(TEST ${name} APPEND PROPERTY LABELS sanitized)
    if(TARGET dimkit_sanitized)
      add_dependencies(dimkit_sanitized ${name})
    endif()
  endif()
endfunction()

# dimkit_add_bench(NAME SRCS ... DEPS ...)
function(dimkit_add_bench name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  dimkit_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
endfunction()
