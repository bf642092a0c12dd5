# Pure decision logic: frame gate, profile switcher, battery models, active-SLAM planner.
# No threads, no files, no DDS (battery readers that touch sysfs live in runtime/).
slamadapt_add_library(policies)
target_link_libraries(slamadapt_policies PUBLIC Eigen3::Eigen)
