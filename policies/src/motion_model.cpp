#include "slamadapt/policies/motion_model.hpp"

#include <cmath>

namespace slamadapt::policies {

std::optional<Eigen::Isometry3d> ConstantVelocityModel::predict(double t_ref_s, double t_cur_s) const {
  const double dt = t_last_ - t_prev_;
  if (!(dt > 0.0) || !std::isfinite(dt)) return std::nullopt;
  const double s = (t_cur_s - t_ref_s) / dt;
  if (!(s >= 0.0 && s <= 100.0)) return std::nullopt;
  const Eigen::Isometry3d D = T_prev_.inverse() * T_last_;
  const Eigen::AngleAxisd aa(D.rotation());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(aa.angle() * s, aa.axis()).toRotationMatrix();
  T.translation() = D.translation() * s;
  return T;
}

}  // namespace slamadapt::policies
