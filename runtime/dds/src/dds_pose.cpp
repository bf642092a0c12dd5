// FramePose -> PoseStamped, Odometry, TFMessage (see dds_pose.hpp).
#include "dds_pose.hpp"

#include "dds_core.hpp"

namespace slamadapt::runtime::dds_detail {

CameraTwist twist_between(const Eigen::Isometry3d& T_world_prev,
                          const Eigen::Isometry3d& T_world_cur, double dt_s) {
  CameraTwist t;
  if (!(dt_s > 0.0)) return t;
  const Eigen::Isometry3d T_prev_cur = T_world_prev.inverse() * T_world_cur;
  const Eigen::AngleAxisd rotation(T_prev_cur.rotation());
  t.linear_mps = T_prev_cur.translation() / dt_s;
  t.angular_radps = rotation.axis() * (rotation.angle() / dt_s);
  return t;
}

namespace {

template <typename Point>
void set_xyz(const Eigen::Vector3d& v, Point& out) {
  out.x = v.x();
  out.y = v.y();
  out.z = v.z();
}

void set_quaternion(const Eigen::Quaterniond& q, geometry_msgs_msg_dds__Quaternion_& out) {
  out.x = q.x();
  out.y = q.y();
  out.z = q.z();
  out.w = q.w();
}

void set_unknown_covariance(double (&covariance)[36]) {
  for (double& c : covariance) c = 0.0;
  covariance[0] = -1.0;
}

}  // namespace

void to_samples(const FramePose& p, const CameraTwist& twist, const std::string& map_frame,
                const std::string& camera_frame, PoseSamples& out) {
  std_msgs_msg_dds__Header_ header{};
  seconds_stamp(p.t_s, header.stamp.sec, header.stamp.nanosec);
  header.frame_id = dds_str(map_frame);
  const Eigen::Vector3d t = p.T_world_cam.translation();
  Eigen::Quaterniond q(p.T_world_cam.rotation());
  q.normalize();

  out.pose.header = header;
  set_xyz(t, out.pose.pose.position);
  set_quaternion(q, out.pose.pose.orientation);

  out.odom.header = header;
  out.odom.child_frame_id = dds_str(camera_frame);
  out.odom.pose.pose = out.pose.pose;
  set_unknown_covariance(out.odom.pose.covariance);
  set_xyz(twist.linear_mps, out.odom.twist.twist.linear);
  set_xyz(twist.angular_radps, out.odom.twist.twist.angular);
  set_unknown_covariance(out.odom.twist.covariance);

  out.transform.header = header;
  out.transform.child_frame_id = dds_str(camera_frame);
  set_xyz(t, out.transform.transform.translation);
  set_quaternion(q, out.transform.transform.rotation);
  out.tf.transforms._buffer = &out.transform;
  out.tf.transforms._length = 1;
  out.tf.transforms._maximum = 1;
  out.tf.transforms._release = false;
}

}  // namespace slamadapt::runtime::dds_detail
