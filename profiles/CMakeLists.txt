# Profile file format (parse, validate, write) and the design space exploration that makes them.
slamadapt_add_library(profiles)
target_link_libraries(slamadapt_profiles
  PUBLIC slamadapt::slam slamadapt::policies
  PRIVATE yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json)
install(DIRECTORY shipped/ DESTINATION ${CMAKE_INSTALL_DATADIR}/slamadapt/profiles)
