# The information-divergence engine: frames in, divergence values out. Depends on frame types only.
slamadapt_add_library(divergence)
target_link_libraries(slamadapt_divergence PUBLIC slamadapt::slam PRIVATE TBB::tbb)
