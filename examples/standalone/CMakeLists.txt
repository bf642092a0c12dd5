# Builds the examples against an *installed* slamadapt, the way a user's project would:
#   cmake --install build/release --prefix /opt/slamadapt
#   cmake -S examples/standalone -B build/standalone -DCMAKE_PREFIX_PATH=/opt/slamadapt
cmake_minimum_required(VERSION 3.25)
project(slamadapt_examples_standalone LANGUAGES CXX)
find_package(slamadapt 0.1 REQUIRED)
file(GLOB example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/../*.cpp)
foreach(src ${example_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE slamadapt::runtime)
endforeach()
# wrap_capture_callback hands OpenCV images to the runtime (opencv_frame.hpp): it needs OpenCV.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
target_link_libraries(wrap_capture_callback PRIVATE opencv_core opencv_imgproc)
add_executable(check_versions ${CMAKE_CURRENT_SOURCE_DIR}/check_versions.cpp)
target_link_libraries(check_versions PRIVATE slamadapt::runtime)
