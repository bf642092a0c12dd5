# The SLAM interface, the built-in dense RGB-D SLAM, the plugin loader, and trajectory/map metrics.
slamadapt_add_library(slam)
target_link_libraries(slamadapt_slam
  PUBLIC slamadapt::frame Eigen3::Eigen
  PRIVATE TBB::tbb ${CMAKE_DL_LIBS} spdlog::spdlog)
# PCL only in .cpp files (reconstruction metrics); its headers compile slowly.
target_include_directories(slamadapt_slam SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(slamadapt_slam PRIVATE ${PCL_LIBRARIES} ${OpenCV_LIBS})

# External SLAM systems as run-time plugins (plugin_abi.h).
add_subdirectory(plugins)
