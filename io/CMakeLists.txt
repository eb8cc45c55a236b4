dimkit_add_library(dimkit_io
  SRCS
    atomic_file.cc
    cloud_header.cc
    cloud_io.cc
    colmap.cc
    dem_io.cc
    dsm_io.cc
    describe.cc
    metashape.cc
    micmac.cc
    xml.cc
    las.cc
    laz/bytes.cc
    laz/chunk_table.cc
    laz/gps_time11.cc
    laz/layered_bytes.cc
    laz/layered_reader.cc
    laz/point10.cc
    laz/pointwise_reader.cc
    laz/registry.cc
    laz/rgb12.cc
    laz/vlr.cc
    pcd.cc
    pcl_module.cc
    grey_io.cc
    raster_io.cc
    scene_io.cc
    sidecar.cc
  PUBLIC_DEPS
    dimkit_core
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    GDAL::GDAL
    TBB::tbb
    ${CMAKE_DL_LIBS}
)
# Where the build puts the modules (beside the dimkit binary), for binaries that run from the
# build tree (tests, benchmarks).
target_compile_definitions(dimkit_io PRIVATE DIMKIT_MODULE_DIR="${PROJECT_BINARY_DIR}/apps")

# PLY / PCD through PCL, whose io library pulls VTK: a module loaded on first use
# (io/pcl_module.h), so that no other command pays for loading it.
add_library(dimkit_pcl_io MODULE pcl_cloud_io.cc)
dimkit_target_defaults(dimkit_pcl_io)
target_link_libraries(dimkit_pcl_io PRIVATE dimkit_core dimkit_pcl)
target_link_options(dimkit_pcl_io PRIVATE "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/pcl_module_exports.map")
set_target_properties(dimkit_pcl_io PROPERTIES PREFIX "lib" OUTPUT_NAME dimkit_pcl
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/apps"
  LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pcl_module_exports.map")
add_dependencies(dimkit_io dimkit_pcl_io)
