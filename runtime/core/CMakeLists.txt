# The runtime: its stages (gate, SLAM, notifier) with their threads and bounded queues, the events
# they publish, and the run's outputs (trajectory, CSV log, summary, plot).
slamadapt_add_library(core)
target_link_libraries(slamadapt_core
  PUBLIC slamadapt::sources slamadapt::divergence slamadapt::policies slamadapt::profiles
         slamadapt::slam Threads::Threads
  PRIVATE ${OpenCV_LIBS} spdlog::spdlog nlohmann_json::nlohmann_json)
