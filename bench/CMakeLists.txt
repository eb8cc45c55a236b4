# Benchmarks: run by hand (not by ctest); each prints medians, a peer's figure and peak memory.
dimkit_add_bench(las_read_bench SRCS las_read_bench.cc DEPS dimkit_io)
dimkit_add_bench(laz_bench SRCS laz_bench.cc DEPS dimkit_io)
target_compile_definitions(laz_bench PRIVATE DIMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dimkit_add_bench(eval_bench SRCS eval_bench.cc DEPS dimkit_eval dimkit_io GDAL::GDAL)
dimkit_add_bench(gt_bench SRCS gt_bench.cc DEPS dimkit_gt dimkit_sim)
dimkit_add_bench(stereo_bench SRCS stereo_bench.cc
  DEPS dimkit_matching dimkit_io dimkit_eval opencv_core opencv_calib3d TBB::tbb)
target_compile_definitions(stereo_bench PRIVATE DIMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dimkit_add_bench(match_bench SRCS match_bench.cc DEPS dimkit_matching dimkit_sim TBB::tbb)
dimkit_add_bench(satellite_stereo_bench SRCS satellite_stereo_bench.cc
  DEPS dimkit_matching dimkit_io opencv_core opencv_calib3d TBB::tbb)
target_compile_definitions(satellite_stereo_bench PRIVATE DIMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dimkit_add_bench(noise_probe SRCS noise_probe.cc DEPS dimkit_matching dimkit_io)
dimkit_add_bench(radiometry_bench SRCS radiometry_bench.cc DEPS dimkit_io GDAL::GDAL)
dimkit_add_bench(lens_bench SRCS lens_bench.cc DEPS dimkit_core opencv_core opencv_calib3d)
dimkit_add_bench(similarity_bench SRCS similarity_bench.cc DEPS dimkit_matching dimkit_sim)
