# One gtest executable per source file under test, mirroring the source tree.
dimkit_add_test(core_camera_test SRCS core/camera_test.cc
  DEPS dimkit_core opencv_core opencv_calib3d)
dimkit_add_test(core_rpc_camera_test SRCS core/rpc_camera_test.cc DEPS dimkit_core dimkit_io GDAL::GDAL)
dimkit_add_test(io_las_test SRCS io/las_test.cc DEPS dimkit_io)
dimkit_add_test(io_raster_io_test SRCS io/raster_io_test.cc DEPS dimkit_io GDAL::GDAL)
dimkit_add_test(io_scene_io_test SRCS io/scene_io_test.cc DEPS dimkit_io)
dimkit_add_test(io_cloud_io_test SRCS io/cloud_io_test.cc DEPS dimkit_io)
dimkit_add_test(apps_info_command_test SRCS apps/info_command_test.cc DEPS dimkit_apps)
dimkit_add_test(apps_synth_command_test SRCS apps/synth_command_test.cc DEPS dimkit_apps)
dimkit_add_test(sim_geometry_test SRCS sim/geometry_test.cc DEPS dimkit_sim)
dimkit_add_test(sim_synthetic_scene_test SRCS sim/synthetic_scene_test.cc DEPS dimkit_sim dimkit_io)
