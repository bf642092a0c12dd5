# The middleware, as sub-libraries of one idea each. Dependencies run one way:
#   sources, divergence  ->  core  ->  report, dds ;   sources, divergence  ->  lab ;   all  ->  cli
# (each may also use slam, profiles and policies). `slamadapt::runtime` is the umbrella a user
# links to get all of them. See docs/architecture.md.
add_subdirectory(sources)
add_subdirectory(divergence)
add_subdirectory(core)
add_subdirectory(report)
add_subdirectory(dds)
add_subdirectory(lab)

add_library(slamadapt_runtime INTERFACE)
add_library(slamadapt::runtime ALIAS slamadapt_runtime)
set_target_properties(slamadapt_runtime PROPERTIES EXPORT_NAME runtime)
target_link_libraries(slamadapt_runtime INTERFACE
  slamadapt::sources slamadapt::divergence slamadapt::core slamadapt::report slamadapt::dds
  slamadapt::lab)
install(TARGETS slamadapt_runtime EXPORT slamadaptTargets)

add_subdirectory(cli)
