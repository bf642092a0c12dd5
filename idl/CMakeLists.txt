# DDS types, ROS 2 naming (slamadapt_msgs::msg::dds_::Name_), compiled with Cyclone DDS's idlc.
# We call idlc directly instead of idlc_generate: that one yields an INTERFACE target whose
# generated .c files are recompiled in every consumer (and cannot be exported). Here they are
# compiled once into a static library that consumers link PRIVATE.
set(idl_files
  builtin_interfaces.idl
  std_msgs.idl)
file(GLOB extra_idl RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/slamadapt_*.idl ${CMAKE_CURRENT_SOURCE_DIR}/sensor_msgs*.idl
     ${CMAKE_CURRENT_SOURCE_DIR}/px4*.idl ${CMAKE_CURRENT_SOURCE_DIR}/geometry_msgs*.idl
     ${CMAKE_CURRENT_SOURCE_DIR}/nav_msgs*.idl ${CMAKE_CURRENT_SOURCE_DIR}/tf2_msgs*.idl)
list(APPEND idl_files ${extra_idl})
find_program(SLAMADAPT_IDLC idlc REQUIRED)  # Debian: cyclonedds-tools
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_sources)
foreach(idl ${idl_files})
  get_filename_component(stem ${idl} NAME_WE)
  add_custom_command(
    OUTPUT ${gen_dir}/${stem}.c ${gen_dir}/${stem}.h
    COMMAND ${SLAMADAPT_IDLC} -Wno-implicit-extensibility -I ${CMAKE_CURRENT_SOURCE_DIR}
            -o ${gen_dir} ${CMAKE_CURRENT_SOURCE_DIR}/${idl}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${idl} ${SLAMADAPT_IDLC}
            ${CMAKE_CURRENT_SOURCE_DIR}/builtin_interfaces.idl ${CMAKE_CURRENT_SOURCE_DIR}/std_msgs.idl
            ${CMAKE_CURRENT_SOURCE_DIR}/geometry_msgs.idl
    COMMENT "idlc ${idl}")
  list(APPEND gen_sources ${gen_dir}/${stem}.c)
endforeach()
add_library(slamadapt_idl_types STATIC ${gen_sources})
add_library(slamadapt::idl_types ALIAS slamadapt_idl_types)
target_include_directories(slamadapt_idl_types PUBLIC $<BUILD_INTERFACE:${gen_dir}>
                                                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/slamadapt/idl>)
target_link_libraries(slamadapt_idl_types PUBLIC CycloneDDS::ddsc)
set_target_properties(slamadapt_idl_types PROPERTIES EXPORT_NAME idl_types)
install(TARGETS slamadapt_idl_types EXPORT slamadaptTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${gen_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/slamadapt/idl FILES_MATCHING PATTERN "*.h")
install(FILES ${idl_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/slamadapt/idl)
# The ROS 2 interface package with the same messages (a colcon workspace builds it; checked field
# by field against these IDL files by tests/unit/dds/ros2_msgs_test.cpp).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/dds/ros2/slamadapt_msgs
        DESTINATION ${CMAKE_INSTALL_DATADIR}/slamadapt/ros2)
