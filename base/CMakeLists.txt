# The bottom of every room: the frame types (Frame, Image, Intrinsics), the one strict number
# parser, the one checked, whole-line, atomic file writer, and CPU lists / thread pinning. Includes nothing of the project.
slamadapt_add_library(base)
target_link_libraries(slamadapt_base PUBLIC Eigen3::Eigen)
