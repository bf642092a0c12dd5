// A small analytic RGB-D scene for kinfu tests: a textured box room with two boxes in it, rendered
// exactly (ray/box intersection) at any pose. Ground truth for depth, intensity and trajectory.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>

#include "slamadapt/base/frame.hpp"

namespace slamadapt::test {

struct Box {
  Eigen::Vector3d lo, hi;
};

class BoxRoom {
 public:
  BoxRoom() = default;

  /// Intensity of a surface point: a smooth texture that differs per wall, so that the photometric
  /// term has gradients and the geometry is not symmetric.
  static double texture(const Eigen::Vector3d& p, int surface) {
    const double a = 3.0 + surface, b = 5.0 - 0.5 * surface;
    return 128.0 + 50.0 * std::sin(a * p.x() + 0.7 * p.z()) * std::cos(b * p.y() + 1.3 * p.z()) +
           20.0 * std::sin(7.0 * (p.x() + p.y() + p.z()));
  }

  /// Distance along `dir` (unit) from `o` to the first surface, and the surface's intensity.
  [[nodiscard]] bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double& t_hit,
                               double& grey) const {
    // Inside the room: the exit point of the room box.
    double t_room = std::numeric_limits<double>::infinity();
    int room_axis = 0;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(dir[a]) < 1e-12) continue;
      const double bound = dir[a] > 0 ? room_.hi[a] : room_.lo[a];
      const double t = (bound - o[a]) / dir[a];
      if (t > 0 && t < t_room) {
        t_room = t;
        room_axis = a;
      }
    }
    t_hit = t_room;
    int surface = room_axis;
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      const Box& b = objects_[i];
      double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int a = 0; a < 3 && !miss; ++a) {
        if (std::abs(dir[a]) < 1e-12) {
          miss = o[a] < b.lo[a] || o[a] > b.hi[a];
          continue;
        }
        double ta = (b.lo[a] - o[a]) / dir[a], tb = (b.hi[a] - o[a]) / dir[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (!miss && t0 <= t1 && t0 > 0 && t0 < t_hit) {
        t_hit = t0;
        surface = 3 + int(i);
      }
    }
    if (!std::isfinite(t_hit)) return false;
    grey = texture(o + t_hit * dir, surface);
    return true;
  }

  /// Renders a frame of `width` x `height` at T_world_cam with 525-based intrinsics scaled.
  [[nodiscard]] slamadapt::Frame render(const Eigen::Isometry3d& T_world_cam, int width, int height,
                                      double t_s = 0.0) const {
    slamadapt::Frame f;
    f.t_s = t_s;
    f.intrinsics = slamadapt::Intrinsics{}.scaled(double(width) / 640.0);
    f.intensity.resize(width, height);
    f.depth_m.resize(width, height);
    f.T_world_cam_gt = T_world_cam;
    const auto& k = f.intrinsics;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        const Eigen::Vector3d dir = (T_world_cam.linear() * ray).normalized();
        double t = 0.0, grey = 0.0;
        if (intersect(T_world_cam.translation(), dir, t, grey)) {
          f.depth_m(u, v) = float(t / ray.norm());
          f.intensity(u, v) = std::uint8_t(std::clamp(grey, 0.0, 255.0));
        } else {
          f.depth_m(u, v) = 0.0f;
        }
      }
    }
    return f;
  }

  /// Camera pose of frame i of a smooth hand-held-like path (starts at identity).
  [[nodiscard]] static Eigen::Isometry3d path_pose(int i) {
    const double s = 0.03 * i;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(0.25 * std::sin(s), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(0.12 * std::sin(1.7 * s), Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(0.08 * std::sin(0.9 * s), Eigen::Vector3d::UnitZ()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.25 * std::sin(0.8 * s), 0.08 * std::sin(1.3 * s),
                                      0.15 * (1.0 - std::cos(s)));
    return T;
  }

 private:
  Box room_{{-2.0, -1.5, -1.0}, {2.0, 1.2, 3.5}};
  std::array<Box, 2> objects_{Box{{-0.9, 0.3, 1.6}, {-0.2, 1.2, 2.3}},
                              Box{{0.4, -0.4, 2.2}, {1.1, 1.2, 2.7}}};
};

}  // namespace slamadapt::test
