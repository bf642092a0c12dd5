<?xml version="1.0"?>
<package format="3">
  <name>slamadapt_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the slamadapt runtime (state, adaptation events, frame decisions, commands)</description>
  <maintainer email="maintainers@example.invalid">slamadapt maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
</package>
