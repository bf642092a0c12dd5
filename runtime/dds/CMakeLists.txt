# DDS on the wire (Cyclone DDS C API): the bridge that mirrors the runtime's state, events and
# decisions and takes battery and commands in, the clients (echo), and the `dds:` image source.
slamadapt_add_library(dds)
target_link_libraries(slamadapt_dds
  PUBLIC slamadapt::core slamadapt::sources
  PRIVATE slamadapt::idl_types spdlog::spdlog)
