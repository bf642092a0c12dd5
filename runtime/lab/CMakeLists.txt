# Offline studies: the DSE runner, dataset difficulty, the active-SLAM simulation, map scores, and
# the gate evaluation (which drives the Runtime, so core is PUBLIC: gate_eval.hpp uses its options).
slamadapt_add_library(lab)
target_link_libraries(slamadapt_lab
  PUBLIC slamadapt::sources slamadapt::divergence slamadapt::core slamadapt::profiles
         slamadapt::slam slamadapt::policies
  PRIVATE ${OpenCV_LIBS} TBB::tbb spdlog::spdlog nlohmann_json::nlohmann_json yaml-cpp)
