dimkit_add_library(dimkit_matching
  SRCS
    consistency.cc
    cost_filter.cc
    cost_volume.cc
    fusion.cc
    geometry.cc
    learned.cc
    learned_kernels.cc
    mosaic.cc
    noise.cc
    options.cc
    plan.cc
    priors.cc
    pyramid.cc
    sgm.cc
    similarity.cc
    sweep.cc
    views.cc
  PUBLIC_DEPS
    dimkit_core
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    TBB::tbb
    opencv_core
    opencv_features2d
    opencv_dnn
    opencv_calib3d
    opencv_imgproc
)
# sqrt without errno: otherwise every std::sqrt in the NCC kernel carries a branch for negative
# input, and the loop stays scalar.
target_compile_options(dimkit_matching PRIVATE -fno-math-errno)
# No contraction of a * b + c into FMAs in the kernels' scalar parts: the AVX2 functions and
# their scalar twins then round alike (the tests hold the cosine twins to equality).
set_source_files_properties(learned_kernels.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
