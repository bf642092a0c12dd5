# Small programs a user copies. Each examples/<name>.cpp becomes example_<name>. They use only the
# exported targets, so examples/standalone/ builds the same files against an installed slamadapt.
file(GLOB example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${example_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(example_${name} ${src})
  target_link_libraries(example_${name} PRIVATE slamadapt::runtime)
  slamadapt_target_defaults(example_${name})
endforeach()
# The capture-callback example hands OpenCV images to the runtime (runtime/sources/opencv_frame.hpp),
# so it links OpenCV's core and imgproc itself, as a user's OpenCV-based driver code would.
target_link_libraries(example_wrap_capture_callback PRIVATE opencv_core opencv_imgproc)
