// Camera trajectories of the synthetic presets (see synthetic.hpp for what each one is).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "synthetic_detail.hpp"

namespace slamadapt::runtime {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Camera-to-world from position and yaw / pitch / roll of the optical axis (camera x right, y down,
// z forward; world z up). yaw about world z from +x, pitch up positive, roll about the optical axis.
Eigen::Isometry3d look_pose(const Eigen::Vector3d& position, double yaw, double pitch, double roll) {
  const Eigen::Vector3d forward(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                                std::sin(pitch));
  const Eigen::Vector3d up_world = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d right = forward.cross(up_world).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R;
  R.col(0) = right;
  R.col(1) = down;
  R.col(2) = forward;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = position;
  return T;
}

struct Segment {  // vacuum: turn on the spot, then drive straight
  double t0_s = 0.0;
  double turn_s = 0.0, drive_s = 0.0;
  Eigen::Vector2d from;
  double yaw_from = 0.0, yaw_to = 0.0;
  Eigen::Vector2d to;
};

}  // namespace

struct SyntheticTrajectory::Impl {
  // handheld (and alternating)
  Eigen::Vector2d centre{3.0, 2.5};
  double rx = 0.7, ry = 0.5, phase[8] = {};
  double direction = 1.0;
  // drone
  Eigen::Vector3d drone_centre{4.0, 3.0, 1.5};
  Eigen::Vector3d drone_amplitude{2.6, 1.8, 0.45};
  // vacuum
  std::vector<Segment> segments;
  double period = 40.0;

  Eigen::Isometry3d handheld(double s, double t) const {
    // s: path parameter in seconds of slow motion; t: wall time (for the hand tremor).
    const double w = kTwoPi / 40.0;
    const double a = direction * w * s + phase[0];
    const Eigen::Vector3d position(centre.x() + rx * std::cos(a), centre.y() + ry * std::sin(a),
                                   1.4 + 0.1 * std::sin(2.0 * w * s + phase[1]));
    const double yaw = direction * w * s + phase[2] + 0.5 * std::sin(3.0 * w * s + phase[3]);
    const double pitch = -0.12 + 0.12 * std::sin(2.0 * w * s + phase[4]);
    const double roll = 0.05 * std::sin(w * s + phase[5]);
    // Hand tremor: a few mrad and a millimetre at 1-4 Hz.
    const double tremor = std::sin(kTwoPi * 1.3 * t + phase[6]) + 0.6 * std::sin(kTwoPi * 2.9 * t + phase[7]);
    return look_pose(position + Eigen::Vector3d(0.0, 0.0, 0.001 * tremor), yaw + 0.002 * tremor,
                     pitch + 0.0015 * std::cos(kTwoPi * 2.1 * t + phase[6]), roll);
  }

  Eigen::Vector3d drone_position(double t) const {
    return drone_centre + Eigen::Vector3d(drone_amplitude.x() * std::sin(kTwoPi * t / 16.0 + phase[0]),
                                          drone_amplitude.y() * std::sin(kTwoPi * t / 12.0 + phase[1]),
                                          drone_amplitude.z() * std::sin(kTwoPi * t / 8.0 + phase[2]));
  }
  Eigen::Vector3d drone_velocity(double t) const {
    const Eigen::Vector3d w(kTwoPi / 16.0, kTwoPi / 12.0, kTwoPi / 8.0);
    return {drone_amplitude.x() * w.x() * std::cos(w.x() * t + phase[0]),
            drone_amplitude.y() * w.y() * std::cos(w.y() * t + phase[1]),
            drone_amplitude.z() * w.z() * std::cos(w.z() * t + phase[2])};
  }
  Eigen::Vector3d drone_acceleration(double t) const {
    const Eigen::Vector3d w(kTwoPi / 16.0, kTwoPi / 12.0, kTwoPi / 8.0);
    return {-drone_amplitude.x() * w.x() * w.x() * std::sin(w.x() * t + phase[0]),
            -drone_amplitude.y() * w.y() * w.y() * std::sin(w.y() * t + phase[1]),
            -drone_amplitude.z() * w.z() * w.z() * std::sin(w.z() * t + phase[2])};
  }
  Eigen::Isometry3d drone(double t) const {
    const Eigen::Vector3d v = drone_velocity(t);
    const Eigen::Vector3d acc = drone_acceleration(t);
    const double speed_xy = std::max(1e-6, v.head<2>().norm());
    const double yaw = std::atan2(v.y(), v.x());
    const double pitch = -0.1 + 0.5 * std::atan2(v.z(), speed_xy);
    // Banking into turns: roll with the lateral acceleration (a multirotor tilts to turn).
    const double lateral = (v.x() * acc.y() - v.y() * acc.x()) / speed_xy;
    const double roll = std::clamp(0.12 * lateral, -0.45, 0.45);
    return look_pose(drone_position(t), yaw, pitch, roll);
  }

  Eigen::Isometry3d vacuum(double t) const {
    t = std::fmod(t, period);
    auto it = std::upper_bound(segments.begin(), segments.end(), t,
                               [](double x, const Segment& s) { return x < s.t0_s; });
    const Segment& s = *(it == segments.begin() ? it : std::prev(it));
    const double local = t - s.t0_s;
    double yaw = s.yaw_to;
    Eigen::Vector2d xy = s.from;
    if (local < s.turn_s) {
      yaw = s.yaw_from + (s.yaw_to - s.yaw_from) * (local / s.turn_s);
    } else {
      const double f = std::min(1.0, (local - s.turn_s) / s.drive_s);
      xy = s.from + f * (s.to - s.from);
    }
    // A ground robot: camera 0.1 m above the floor, tilted up slightly, with a small floor bump.
    const double bump = 0.004 * std::sin(kTwoPi * 3.0 * t);
    return look_pose(Eigen::Vector3d(xy.x(), xy.y(), 0.1 + 0.002 * std::sin(kTwoPi * 5.0 * t)), yaw,
                     0.05 + bump, 0.0);
  }
};

SyntheticTrajectory::SyntheticTrajectory(SyntheticPreset preset, std::uint64_t seed)
    : preset_(preset) {
  auto impl = std::make_shared<Impl>();
  detail::SplitMix rng(seed * 7919 + std::uint64_t(preset));
  for (double& p : impl->phase) p = rng.uniform(0.0, kTwoPi);
  switch (preset) {
    case SyntheticPreset::kHandheld:
    case SyntheticPreset::kAlternating:
      impl->centre = {3.0 + rng.uniform(-0.2, 0.2), 2.5 + rng.uniform(-0.2, 0.2)};
      impl->rx = rng.uniform(0.5, 0.8);
      impl->ry = rng.uniform(0.4, 0.6);
      impl->direction = rng.uniform() < 0.5 ? -1.0 : 1.0;
      // handheld: 40 s loop; alternating: s(t) advances 14 s of path per 6 s, so 120 s.
      impl->period = preset == SyntheticPreset::kHandheld ? 40.0 : 120.0;
      break;
    case SyntheticPreset::kDrone: {
      // Choose phases so that the horizontal speed never nearly vanishes (yaw follows it).
      for (int attempt = 0; attempt < 100; ++attempt) {
        double min_speed = 1e9;
        for (double t = 0.0; t < 48.0; t += 0.02) min_speed = std::min(min_speed, impl->drone_velocity(t).head<2>().norm());
        if (min_speed > 0.45) break;
        impl->phase[0] = rng.uniform(0.0, kTwoPi);
        impl->phase[1] = rng.uniform(0.0, kTwoPi);
      }
      impl->period = 48.0;
      break;
    }
    case SyntheticPreset::kVacuum: {
      // A closed tour of random waypoints in a 10 x 8 m room, kept 1.5 m from the walls.
      constexpr double kDriveSpeed = 0.3;  // m/s
      constexpr double kTurnRate = 0.8;    // rad/s
      std::vector<Eigen::Vector2d> waypoints;
      for (int k = 0; k < 7; ++k) waypoints.emplace_back(rng.uniform(1.5, 8.5), rng.uniform(1.5, 6.5));
      double t0 = 0.0;
      // Start facing the way the tour ends (last waypoint -> first), so that the loop is seamless.
      const Eigen::Vector2d arrival = waypoints.front() - waypoints.back();
      double yaw = std::atan2(arrival.y(), arrival.x());
      for (std::size_t k = 0; k < waypoints.size(); ++k) {
        const Eigen::Vector2d from = waypoints[k];
        const Eigen::Vector2d to = waypoints[(k + 1) % waypoints.size()];
        double target = std::atan2(to.y() - from.y(), to.x() - from.x());
        while (target - yaw > kPi) target -= kTwoPi;
        while (target - yaw < -kPi) target += kTwoPi;
        Segment s;
        s.t0_s = t0;
        s.from = from;
        s.to = to;
        s.yaw_from = yaw;
        s.yaw_to = target;
        s.turn_s = std::max(0.05, std::abs(target - yaw) / kTurnRate);
        s.drive_s = std::max(0.05, (to - from).norm() / kDriveSpeed);
        t0 += s.turn_s + s.drive_s;
        yaw = target;
        impl->segments.push_back(s);
      }
      impl->period = t0;
      break;
    }
  }
  impl_ = std::move(impl);
}

Eigen::Isometry3d SyntheticTrajectory::T_world_cam(double t_s) const {
  switch (preset_) {
    case SyntheticPreset::kHandheld:
      return impl_->handheld(t_s, t_s);
    case SyntheticPreset::kAlternating: {
      // Slow (x1) on [6k, 6k + 4) s, fast (x5) on [6k + 4, 6k + 6) s: 14 s of path per cycle.
      const double cycle = std::floor(t_s / 6.0);
      const double tau = t_s - 6.0 * cycle;
      const double s = 14.0 * cycle + (tau < 4.0 ? tau : 4.0 + 5.0 * (tau - 4.0));
      return impl_->handheld(s, t_s);
    }
    case SyntheticPreset::kDrone:
      return impl_->drone(t_s);
    case SyntheticPreset::kVacuum:
      return impl_->vacuum(t_s);
  }
  return Eigen::Isometry3d::Identity();
}

double SyntheticTrajectory::period_s() const { return impl_->period; }

}  // namespace slamadapt::runtime
