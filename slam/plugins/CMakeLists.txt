# SLAM plugins: shared libraries speaking the C ABI of slam/include/slamadapt/slam/plugin_abi.h,
# loaded at run time by slam::PluginPipeline (make_pipeline("plugin:/path/lib.so")).
# A plugin needs only that one C header; it does not link slamadapt.

set(SLAMADAPT_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/plugins)

# slamadapt_add_plugin(<target> <sources...>): a dlopen-able module with only the entry visible.
function(slamadapt_add_plugin target)
  add_library(${target} MODULE ${ARGN})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/slam/include)
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    CXX_VISIBILITY_PRESET hidden
    C_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${SLAMADAPT_PLUGIN_OUTPUT_DIR})
  slamadapt_target_defaults(${target})
endfunction()

# OpenCV contrib rgbd frame-to-frame odometry (the baseline of the benchmarks, and the plugin the
# tests load).
slamadapt_add_plugin(slamadapt_plugin_opencv_rgbd opencv_rgbd/opencv_rgbd_plugin.cpp)
target_include_directories(slamadapt_plugin_opencv_rgbd SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(slamadapt_plugin_opencv_rgbd PRIVATE opencv_core opencv_rgbd)
install(TARGETS slamadapt_plugin_opencv_rgbd
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/slamadapt/plugins)

# Deliberately broken plugins for the loader's error tests (never installed).
if(SLAMADAPT_BUILD_TESTS)
  slamadapt_add_plugin(slamadapt_plugin_test_wrong_abi testing/wrong_abi_plugin.c)
  slamadapt_add_plugin(slamadapt_plugin_test_no_entry testing/no_entry_plugin.c)
  # Throws, fails, stalls or returns NaN poses by parameter: the runtime's fault tests load it.
  slamadapt_add_plugin(slamadapt_plugin_test_faults testing/fault_plugin.cpp)
endif()

# Tests and benchmarks are defined after slam/, so wire them up at the end of the top directory:
# test_plugin* and bench_* targets get the plugin paths as compile definitions and build the
# plugins first (a missing plugin is then a test failure, never a skip); so do the integration
# tests of faults (test_*fault*), which load the fault plugin into `slamadapt run`.
function(slamadapt_wire_plugin_consumers)
  if(NOT TARGET slamadapt_test_support)
    return()
  endif()
  get_property(consumers DIRECTORY ${PROJECT_SOURCE_DIR}/tests PROPERTY BUILDSYSTEM_TARGETS)
  foreach(consumer ${consumers})
    if(consumer MATCHES "fault" AND TARGET slamadapt_plugin_test_faults)
      add_dependencies(${consumer} slamadapt_plugin_test_faults)
      target_compile_definitions(${consumer} PRIVATE
        SLAMADAPT_TEST_FAULT_PLUGIN="$<TARGET_FILE:slamadapt_plugin_test_faults>")
    endif()
    if(consumer MATCHES "^(test_plugin|bench_)")
      add_dependencies(${consumer} slamadapt_plugin_opencv_rgbd)
      target_compile_definitions(${consumer} PRIVATE
        SLAMADAPT_OPENCV_RGBD_PLUGIN="$<TARGET_FILE:slamadapt_plugin_opencv_rgbd>")
      if(TARGET slamadapt_plugin_test_wrong_abi)
        add_dependencies(${consumer} slamadapt_plugin_test_wrong_abi slamadapt_plugin_test_no_entry)
        target_compile_definitions(${consumer} PRIVATE
          SLAMADAPT_TEST_WRONG_ABI_PLUGIN="$<TARGET_FILE:slamadapt_plugin_test_wrong_abi>"
          SLAMADAPT_TEST_NO_ENTRY_PLUGIN="$<TARGET_FILE:slamadapt_plugin_test_no_entry>")
      endif()
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL slamadapt_wire_plugin_consumers)
