# The SLAM interface, the built-in dense RGB-D SLAM, the plugin loader, and trajectory/map metrics.
slamadapt_add_library(slam)
target_link_libraries(slamadapt_slam
  PUBLIC slamadapt::frame Eigen3::Eigen
  PRIVATE TBB::tbb ${CMAKE_DL_LIBS} spdlog::spdlog)
