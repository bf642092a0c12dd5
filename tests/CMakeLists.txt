# Tests. Every file is picked up by its name, so adding a test needs no CMake edit:
#   unit/<library>/<name>_test.cpp      -> executable test_<name>, label "unit", links <library> only
#   unit/<library>/<name>_data_test.cpp -> label "data" instead (needs ../shared/data; skipped outside CI)
#   integration/<name>_test.cpp   -> label "integration" ("data" for *_data_test.cpp)
#   fuzz/<name>_fuzz.cpp          -> fuzz target; CTest replays fuzz/corpus/<name>/*  (label "fuzz")
#   bench/bench_<name>.cpp        -> Google Benchmark executable (not run by CTest; see docs/BENCHMARKS.md)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

set(SLAMADAPT_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real data for tests (TUM fr1_rpy, trajectories); env SLAMADAPT_DATA_DIR overrides at run time")

# What every test may use besides the project: helpers in support/, third-party libraries, paths.
add_library(slamadapt_test_support INTERFACE)
target_include_directories(slamadapt_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(slamadapt_test_support INTERFACE
  SLAMADAPT_DEFAULT_DATA_DIR="${SLAMADAPT_DATA_DIR}"
  SLAMADAPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SLAMADAPT_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(slamadapt_test_support INTERFACE ${OpenCV_LIBS} nlohmann_json::nlohmann_json
                      yaml-cpp Eigen3::Eigen)

# Unit tests live in unit/<library>/ and link that library alone, so the build itself checks that a
# library's tests (and so the library) need nothing above it. Data tests of slam/ and divergence/
# also link sources: they read the TUM folders through it. Integration tests link everything.
set(slamadapt_unit_links_base slamadapt::base)
set(slamadapt_unit_links_policies slamadapt::policies)
set(slamadapt_unit_links_profiles slamadapt::profiles)
set(slamadapt_unit_links_slam slamadapt::slam)
set(slamadapt_unit_links_sources slamadapt::sources)
set(slamadapt_unit_links_divergence slamadapt::divergence)
set(slamadapt_unit_links_core slamadapt::core)
set(slamadapt_unit_links_report slamadapt::report)
set(slamadapt_unit_links_dds slamadapt::dds)
set(slamadapt_unit_links_lab slamadapt::lab)
set(slamadapt_data_extra_links_slam slamadapt::sources)
set(slamadapt_data_extra_links_divergence slamadapt::sources)

# slamadapt_add_gtests(<folder> <label> <links...>)
function(slamadapt_add_gtests folder label)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  get_filename_component(module ${folder} NAME)
  foreach(src ${test_sources})
    get_filename_component(stem ${src} NAME_WE)
    string(REGEX REPLACE "_test$" "" name ${stem})
    # One label per test: gtest_discover_tests cannot pass a list of labels through (the second
    # would be read as a property name). Data tests are labelled "data" instead of their folder's.
    set(labels ${label})
    set(links ${ARGN})
    if(stem MATCHES "_data_test$")
      set(labels data)
      list(APPEND links ${slamadapt_data_extra_links_${module}})
    endif()
    add_executable(test_${name} ${src})
    if(labels STREQUAL "unit")
      set_property(GLOBAL APPEND PROPERTY SLAMADAPT_UNIT_TEST_TARGETS test_${name})
    endif()
    target_link_libraries(test_${name} PRIVATE ${links} slamadapt_test_support GTest::gtest
                                               GTest::gmock GTest::gtest_main Threads::Threads)
    slamadapt_target_defaults(test_${name})
    gtest_discover_tests(test_${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS "${labels}" ENVIRONMENT "SLAMADAPT_TEST=1")
  endforeach()
endfunction()

# A ThreadSanitizer tree holds only the tests of code with threads: the runtime's stages (core),
# real-time playback (sources), the DDS bridge (dds) and the integration tests that run them
# together. The other libraries are single-threaded; their tests run under ASan + UBSan.
if(SLAMADAPT_SANITIZERS STREQUAL "thread")
  set(slamadapt_test_modules sources core report dds)
else()
  set(slamadapt_test_modules base policies profiles slam sources divergence core report dds lab)
endif()

if(SLAMADAPT_BUILD_TESTS)
  foreach(module ${slamadapt_test_modules})
    slamadapt_add_gtests(unit/${module} unit ${slamadapt_unit_links_${module}})
  endforeach()
  slamadapt_add_gtests(integration integration slamadapt::runtime slamadapt::idl_types
                       CycloneDDS::ddsc)

  # Fuzz targets: built with libFuzzer under clang (SLAMADAPT_LIBFUZZER=ON, preset `fuzz`,
  # scripts/fuzz.sh), otherwise linked with a replay driver so that CTest runs every seed of the
  # corpus through the target. Each target names the one library whose parser it fuzzes.
  set(slamadapt_fuzz_links_profile_file slamadapt::profiles)
  set(slamadapt_fuzz_links_param_space slamadapt::profiles)
  set(slamadapt_fuzz_links_trajectory slamadapt::slam)
  set(slamadapt_fuzz_links_tum_list slamadapt::sources)
  set(slamadapt_fuzz_links_source_string slamadapt::sources)
  set(slamadapt_fuzz_links_battery_csv slamadapt::sources)
  # dds_sample decodes as the bridge does, with its internal mapping (runtime/dds/src).
  set(slamadapt_fuzz_links_dds_sample slamadapt::dds slamadapt::idl_types CycloneDDS::ddsc)
  set(slamadapt_fuzz_includes_dds_sample ${PROJECT_SOURCE_DIR}/runtime/dds/src)
  file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzz.cpp)
  if(SLAMADAPT_SANITIZERS STREQUAL "thread")
    set(fuzz_sources)  # parsers are single-threaded
  endif()
  foreach(src ${fuzz_sources})
    get_filename_component(stem ${src} NAME_WE)
    string(REGEX REPLACE "_fuzz$" "" name ${stem})
    if(NOT DEFINED slamadapt_fuzz_links_${name})
      message(FATAL_ERROR "fuzz/${stem}.cpp: set slamadapt_fuzz_links_${name} in tests/CMakeLists.txt "
                          "to the library it fuzzes")
    endif()
    if(SLAMADAPT_LIBFUZZER)
      add_executable(fuzz_${name} ${src})
      target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    else()
      add_executable(fuzz_${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay_main.cpp)
    endif()
    target_link_libraries(fuzz_${name} PRIVATE ${slamadapt_fuzz_links_${name}} slamadapt_test_support)
    target_include_directories(fuzz_${name} PRIVATE ${slamadapt_fuzz_includes_${name}})
    slamadapt_target_defaults(fuzz_${name})
    set_property(GLOBAL APPEND PROPERTY SLAMADAPT_UNIT_TEST_TARGETS fuzz_${name})
    set_property(GLOBAL APPEND PROPERTY SLAMADAPT_FUZZ_TARGETS fuzz_${name})
    add_test(NAME fuzz_replay_${name}
             COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz)
  endforeach()
  get_property(fuzz_targets GLOBAL PROPERTY SLAMADAPT_FUZZ_TARGETS)
  add_custom_target(slamadapt_fuzz_targets DEPENDS ${fuzz_targets})

  # What the sanitizer run needs: unit tests, fuzz replays, and the program some unit tests call.
  get_property(unit_targets GLOBAL PROPERTY SLAMADAPT_UNIT_TEST_TARGETS)
  add_custom_target(slamadapt_unit_tests DEPENDS ${unit_targets} slamadapt)
endif()

if(SLAMADAPT_BUILD_BENCHMARKS)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_*.cpp)
  foreach(src ${bench_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE slamadapt::runtime slamadapt::idl_types CycloneDDS::ddsc
                                          slamadapt_test_support benchmark::benchmark ${PCL_LIBRARIES})
    target_include_directories(${name} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    slamadapt_target_defaults(${name})
  endforeach()
endif()

# find_package(slamadapt) from an installed tree builds and links the examples.
if(SLAMADAPT_BUILD_TESTS AND NOT SLAMADAPT_SANITIZERS)
  add_test(NAME install_find_package
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/check-install.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR})
  set_tests_properties(install_find_package PROPERTIES LABELS install RUN_SERIAL TRUE TIMEOUT 900)
endif()

# The include rules of docs/architecture.md (which library may include which), and proof that the
# checker catches a violation.
if(SLAMADAPT_BUILD_TESTS)
  add_test(NAME include_rules COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/check-include-rules.sh
                                      ${PROJECT_SOURCE_DIR})
  add_test(NAME include_rules_self_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/check-include-rules.sh --self-test)
  set_tests_properties(include_rules include_rules_self_test PROPERTIES LABELS unit)
endif()
