dimkit_add_library(dimkit_gt
  SRCS
    coregister.cc
    densify.cc
    gt_options.cc
    knn_grid.cc
    outliers.cc
    pipeline.cc
    reproject.cc
    selection.cc
    training_pairs.cc
    visibility.cc
    walls.cc
  PUBLIC_DEPS
    dimkit_core
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    TBB::tbb
    CGAL::CGAL
    Ceres::ceres
    opencv_core
    opencv_calib3d
    opencv_features2d
    opencv_imgproc
    dimkit_pcl
)
# CGAL is header-only here; its exact predicates need frounding-math to be safe.
target_compile_options(dimkit_gt PRIVATE -frounding-math)
