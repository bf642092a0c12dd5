// The gate's motion model: constant velocity from SLAM's last two tracked poses. Fed with each
// tracked pose (any order of calls on one thread); predicts the camera's motion between two
// stamps, T_ref_cur = D^s with D = T_prev^-1 T_last and s = (t_cur - t_ref) / (t_last - t_prev),
// angle and translation scaled alike. Seconds and metres. No allocation.
#pragma once

#include <limits>
#include <optional>

#include <Eigen/Geometry>

namespace slamadapt::policies {

class ConstantVelocityModel {
 public:
  /// A tracked pose (world from camera) at stamp t_s; the older of the two held is forgotten.
  void add_tracked_pose(const Eigen::Isometry3d& T_world_cam, double t_s) {
    T_prev_ = T_last_;
    t_prev_ = t_last_;
    T_last_ = T_world_cam;
    t_last_ = t_s;
  }
  /// T_ref_cur for a frame at t_cur_s against one at t_ref_s; nullopt before two poses, for a
  /// time step that is not positive and finite, or for s outside [0, 100].
  [[nodiscard]] std::optional<Eigen::Isometry3d> predict(double t_ref_s, double t_cur_s) const;

 private:
  Eigen::Isometry3d T_prev_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_last_ = Eigen::Isometry3d::Identity();
  double t_prev_ = std::numeric_limits<double>::quiet_NaN();  // NaN: no pose yet
  double t_last_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace slamadapt::policies
