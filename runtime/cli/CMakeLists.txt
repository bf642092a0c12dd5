# The `slamadapt` program: one file per sub-command.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(slamadapt ${cli_sources})
target_link_libraries(slamadapt PRIVATE slamadapt::runtime CLI11::CLI11 ${OpenCV_LIBS}
                                        spdlog::spdlog nlohmann_json::nlohmann_json)
slamadapt_target_defaults(slamadapt)
install(TARGETS slamadapt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Where the README and docs say it is: build/<preset>/runtime/slamadapt.
set_target_properties(slamadapt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/runtime)
