# The run's report: the files of an output folder (trajectory, frames.csv, events.jsonl,
# summary.json, plot.png), the one JSON form of events and state, the printed summary and the
# progress line. `slamadapt run`, the examples and any embedding program use it alike.
slamadapt_add_library(report)
target_link_libraries(slamadapt_report
  PUBLIC slamadapt::core slamadapt::sources slamadapt::profiles slamadapt::slam
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
