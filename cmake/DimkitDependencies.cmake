# Every external dependency, found once. All come from Debian bookworm (scripts/setup).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GDAL CONFIG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d features2d)
find_package(Threads REQUIRED)
find_package(CGAL REQUIRED)
find_package(Ceres 2.1 REQUIRED)
# PCL's config pulls VTK, and VTK asks for MPI: find MPI's C part first.
find_package(MPI COMPONENTS C)
find_package(PCL 1.12 REQUIRED COMPONENTS common io filters)
if(DIMKIT_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(DIMKIT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# PCL exports include dirs and libraries as variables; wrap them in one target so that only
# io/cloud_io.cc sees PCL headers (they are slow to compile).
add_library(dimkit_pcl INTERFACE)
target_include_directories(dimkit_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(dimkit_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(dimkit_pcl INTERFACE ${PCL_DEFINITIONS})
