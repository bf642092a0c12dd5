# ROS 2 interface package matching slamadapt's DDS types, so a ROS 2 node (rmw_cyclonedds_cpp)
# subscribes to slamadapt's topics directly. Copy this folder into a colcon workspace.
cmake_minimum_required(VERSION 3.8)
project(slamadapt_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/State.msg msg/AdaptationEvent.msg msg/FrameDecision.msg msg/Command.msg
  DEPENDENCIES std_msgs)
ament_package()
