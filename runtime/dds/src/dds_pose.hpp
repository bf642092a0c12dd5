// Internal: a FramePose as the three ROS 2 messages the bridge publishes for it — PoseStamped,
// Odometry (pose + twist from the previous tracked pose) and the TFMessage of map -> camera.
//
// Frames: the pose is T_world_cam (camera-to-world), so the transform map_frame -> camera_frame
// of tf2 is T_world_cam itself (tf2's transform from parent to child expresses the child's pose in
// the parent). The twist of nav_msgs/Odometry is in child_frame_id (the camera), as ROS defines it:
// with dT = T_prev^-1 * T_cur over dt = t_cur - t_prev, linear = dT.translation / dt and
// angular = angle-axis(dT.rotation) / dt. Covariances are unknown: element 0 is -1, the rest 0
// (the sensor_msgs convention for "no estimate").
#pragma once

#include <string>

#include "geometry_msgs.h"
#include "nav_msgs.h"
#include "slamadapt/runtime/core/events.hpp"
#include "tf2_msgs.h"

namespace slamadapt::runtime::dds_detail {

using PoseStampedSample = geometry_msgs_msg_dds__PoseStamped_;
using OdometrySample = nav_msgs_msg_dds__Odometry_;
using TransformStampedSample = geometry_msgs_msg_dds__TransformStamped_;
using TfSample = tf2_msgs_msg_dds__TFMessage_;

/// Linear (m/s) and angular (rad/s) velocity of the camera in its own frame between two poses.
struct CameraTwist {
  Eigen::Vector3d linear_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_radps = Eigen::Vector3d::Zero();
};
/// Zero when dt_s is not > 0 (first pose, repeated or reversed stamps).
[[nodiscard]] CameraTwist twist_between(const Eigen::Isometry3d& T_world_prev,
                                        const Eigen::Isometry3d& T_world_cur, double dt_s);

/// The samples of one pose. `map_frame` and `camera_frame` must outlive the dds_write calls (the
/// samples' strings point into them); `transforms` is the TFMessage's one-element sequence buffer.
struct PoseSamples {
  PoseStampedSample pose{};
  OdometrySample odom{};
  TransformStampedSample transform{};
  TfSample tf{};
};
void to_samples(const FramePose& p, const CameraTwist& twist, const std::string& map_frame,
                const std::string& camera_frame, PoseSamples& out);

}  // namespace slamadapt::runtime::dds_detail
