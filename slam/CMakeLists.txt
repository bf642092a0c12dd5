# The SLAM interface, the built-in dense RGB-D SLAM, the plugin loader, and trajectory/map metrics.
slamadapt_add_library(slam)
target_link_libraries(slamadapt_slam
  PUBLIC slamadapt::base Eigen3::Eigen
  PRIVATE TBB::tbb ${CMAKE_DL_LIBS} spdlog::spdlog)
# PCL only in .cpp files (reconstruction metrics); its headers compile slowly.
target_include_directories(slamadapt_slam SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(slamadapt_slam PRIVATE ${PCL_LIBRARIES} ${OpenCV_LIBS})
# gcc 12 reports a false -Warray-bounds inside Eigen's SSE load of a Vector3f that PCL's templates
# instantiate (xmmintrin.h: "__m128_u[0] is partly outside array bounds"); the access is Eigen's
# documented unaligned 3-vector path. Silence it for the one PCL file only.
set_source_files_properties(src/metrics/map_metrics.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)

# External SLAM systems as run-time plugins (plugin_abi.h).
add_subdirectory(plugins)
