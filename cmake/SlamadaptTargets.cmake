# Helpers shared by every folder's CMakeLists.txt.

# Warnings (and -Werror with SLAMADAPT_WERROR), sanitizers and libFuzzer's coverage, applied per
# target, never globally.
function(slamadapt_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
  if(SLAMADAPT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(SLAMADAPT_SANITIZERS)
    target_compile_options(${target} PRIVATE -fsanitize=${SLAMADAPT_SANITIZERS} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=${SLAMADAPT_SANITIZERS})
  endif()
  if(SLAMADAPT_SANITIZERS STREQUAL "thread")
    # TBB runs one thread under ThreadSanitizer (slam/src/tsan_serial_tbb.cpp says why).
    target_compile_definitions(${target} PRIVATE SLAMADAPT_TSAN=1)
  endif()
  if(SLAMADAPT_LIBFUZZER)
    # Coverage feedback from every library, not only from the fuzz target's own file.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# slamadapt_add_library(<folder>): target slamadapt_<folder>, alias slamadapt::<folder>, public
# headers in <folder>/include, sources: every .cpp under <folder>/src (re-globbed at build time, so
# adding a file needs no CMake edit), installed and exported. Each library also gets a generated
# `slamadapt_<folder>_version()` so that a consumer of the installed package can check what it
# linked.
function(slamadapt_add_library name)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  set(version_cpp ${CMAKE_CURRENT_BINARY_DIR}/slamadapt_${name}_version.cpp)
  file(WRITE ${version_cpp}.in
       "extern \"C\" const char* slamadapt_${name}_version() { return \"@PROJECT_VERSION@\"; }\n")
  configure_file(${version_cpp}.in ${version_cpp} @ONLY)
  add_library(slamadapt_${name} ${sources} ${version_cpp})
  add_library(slamadapt::${name} ALIAS slamadapt_${name})
  set_target_properties(slamadapt_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME slamadapt_${name})
  target_include_directories(slamadapt_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(slamadapt_${name} PUBLIC cxx_std_20)
  slamadapt_target_defaults(slamadapt_${name})
  install(TARGETS slamadapt_${name} EXPORT slamadaptTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
    install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endfunction()
