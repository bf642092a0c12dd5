# Frame sources (TUM/ICL-NUIM folders, synthetic scene, OpenNI2 camera, real-time playback, TUM
# writer) and battery readers: everything that brings outside data in, except DDS (runtime/dds
# registers the `dds:` scheme).
slamadapt_add_library(sources)
target_link_libraries(slamadapt_sources
  PUBLIC slamadapt::slam slamadapt::policies Threads::Threads
  PRIVATE ${OpenCV_LIBS} TBB::tbb spdlog::spdlog)
if(OPENNI2_FOUND)
  target_link_libraries(slamadapt_sources PRIVATE PkgConfig::OPENNI2)
  target_compile_definitions(slamadapt_sources PRIVATE SLAMADAPT_HAVE_OPENNI2=1)
endif()
