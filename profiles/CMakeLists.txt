# Profile file format (parse, validate, write) and the design space exploration that makes them.
slamadapt_add_library(profiles)
target_link_libraries(slamadapt_profiles
  PUBLIC slamadapt::slam slamadapt::policies
  PRIVATE yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json)
install(DIRECTORY shipped/ DESTINATION ${CMAKE_INSTALL_DATADIR}/slamadapt/profiles)
# A build tree finds the shipped profiles the way an installed copy does, relative to the program
# (<bin>/../share/slamadapt/profiles; the program is build/<preset>/runtime/slamadapt), wherever the
# build folder and the working directory are. Copied at build time, so edits reach it.
file(GLOB slamadapt_shipped_profiles CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shipped/*.yaml)
set(slamadapt_build_profiles_dir ${PROJECT_BINARY_DIR}/share/slamadapt/profiles)
set(slamadapt_build_profiles)
foreach(file ${slamadapt_shipped_profiles})
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${slamadapt_build_profiles_dir}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${slamadapt_build_profiles_dir}/${name}
                     DEPENDS ${file} VERBATIM)
  list(APPEND slamadapt_build_profiles ${slamadapt_build_profiles_dir}/${name})
endforeach()
add_custom_target(slamadapt_build_tree_profiles ALL DEPENDS ${slamadapt_build_profiles})
add_dependencies(slamadapt_profiles slamadapt_build_tree_profiles)
