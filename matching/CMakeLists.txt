# The matching module has no sources yet (see matching.h); its target exists so the layering is
# declared once.
add_library(dimkit_matching INTERFACE)
target_include_directories(dimkit_matching INTERFACE "${PROJECT_SOURCE_DIR}")
target_link_libraries(dimkit_matching INTERFACE dimkit_core)
