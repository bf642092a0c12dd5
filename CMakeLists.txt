cmake_minimum_required(VERSION 3.25)
project(slamadapt VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Run-time adaptation middleware for embedded RGB-D SLAM")

option(BUILD_SHARED_LIBS "Build slamadapt's libraries as shared libraries (their private dependencies then stay private)" ON)
option(SLAMADAPT_BUILD_TESTS "Build unit, integration and fuzz tests" ON)
option(SLAMADAPT_BUILD_BENCHMARKS "Build benchmarks in tests/bench" ON)
option(SLAMADAPT_BUILD_EXAMPLES "Build examples/ against the in-tree targets" ON)
option(SLAMADAPT_WERROR "Treat compiler warnings as errors" OFF)
set(SLAMADAPT_SANITIZERS "" CACHE STRING "Sanitizers to build with: '', 'address,undefined' or 'thread'")
option(SLAMADAPT_LIBFUZZER "Build the fuzz targets as libFuzzer fuzzers (clang; docs/fuzzing.md)" OFF)
if(SLAMADAPT_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SLAMADAPT_LIBFUZZER needs clang (e.g. CXX=clang++ CC=clang, preset fuzz)")
  endif()
  if(NOT SLAMADAPT_SANITIZERS)
    message(FATAL_ERROR "SLAMADAPT_LIBFUZZER: set SLAMADAPT_SANITIZERS (address,undefined) too, "
                        "or a fuzzer finds only what crashes outright")
  endif()
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
# Installed programs and plugins find the installed libraries (after GNUInstallDirs: it sets LIBDIR).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(SlamadaptTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d rgbd)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Threads REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features registration io)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OPENNI2 IMPORTED_TARGET libopenni2)

add_subdirectory(base)
add_subdirectory(policies)
add_subdirectory(profiles)
add_subdirectory(idl)
add_subdirectory(slam)
add_subdirectory(runtime)

if(SLAMADAPT_BUILD_TESTS OR SLAMADAPT_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLAMADAPT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# Package config: find_package(slamadapt) after cmake --install.
include(CMakePackageConfigHelpers)
install(EXPORT slamadaptTargets NAMESPACE slamadapt::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slamadapt)
configure_package_config_file(cmake/slamadaptConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/slamadaptConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slamadapt)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/slamadaptConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/slamadaptConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/slamadaptConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slamadapt)
