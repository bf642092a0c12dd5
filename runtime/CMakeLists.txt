# Frame types (header-only target slamadapt::frame, used by every folder), sources, the divergence
# engine, the runtime that owns threads and queues, and the `slamadapt` program.
add_library(slamadapt_frame INTERFACE)
add_library(slamadapt::frame ALIAS slamadapt_frame)
set_target_properties(slamadapt_frame PROPERTIES EXPORT_NAME frame)
target_include_directories(slamadapt_frame INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(slamadapt_frame INTERFACE Eigen3::Eigen)
target_compile_features(slamadapt_frame INTERFACE cxx_std_20)
install(TARGETS slamadapt_frame EXPORT slamadaptTargets)

slamadapt_add_library(runtime)
target_link_libraries(slamadapt_runtime
  PUBLIC slamadapt::frame slamadapt::policies slamadapt::profiles slamadapt::slam Threads::Threads
  PRIVATE slamadapt::idl_types ${OpenCV_LIBS} TBB::tbb spdlog::spdlog nlohmann_json::nlohmann_json
          yaml-cpp)
if(OPENNI2_FOUND)
  target_link_libraries(slamadapt_runtime PRIVATE PkgConfig::OPENNI2)
  target_compile_definitions(slamadapt_runtime PRIVATE SLAMADAPT_HAVE_OPENNI2=1)
endif()

# The command-line program: one file per sub-command under cli/.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(slamadapt ${cli_sources})
target_link_libraries(slamadapt PRIVATE slamadapt::runtime CLI11::CLI11 ${OpenCV_LIBS}
                                        spdlog::spdlog nlohmann_json::nlohmann_json)
slamadapt_target_defaults(slamadapt)
install(TARGETS slamadapt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
