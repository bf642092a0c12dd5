// Internal to the synthetic renderer: the scene's primitives and materials, its ray caster, and
// small math helpers shared by the scene, the renderer, the trajectories and the source.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "slamadapt/runtime/sources/synthetic.hpp"

namespace slamadapt::runtime::detail {

/// splitmix64: a counter-based hash, so random numbers depend on (seed, index) only.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Deterministic generator for scene layout (not on the per-pixel path).
class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : state_(mix64(seed ^ 0x5DEECE66Dull)) {}
  std::uint64_t next() { return mix64(state_++); }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int below(int n) { return int(uniform() * n); }

 private:
  std::uint64_t state_;
};

enum class Pattern : std::uint8_t { kNoise, kStripes, kTiles, kPlain, kBlotches };

struct Material {
  Eigen::Vector3f base{0.5f, 0.5f, 0.5f};  ///< albedo in [0, 1]
  Eigen::Vector3f alt{0.3f, 0.3f, 0.3f};   ///< second colour the pattern mixes in
  Pattern pattern = Pattern::kNoise;
  float frequency = 4.0f;  ///< per metre
  float amplitude = 1.0f;  ///< how far the pattern moves from `base` towards `alt` (0 = plain)
};

/// Box with yaw about world z: points p with |R(-yaw) (p - centre)| <= half (per axis).
struct Box {
  Eigen::Vector3d centre;
  Eigen::Vector3d half;
  double cos_yaw = 1.0, sin_yaw = 0.0;
  double bound_radius = 0.0;  ///< |half|, for the cheap rejection test
  int material = 0;
};

struct Sphere {
  Eigen::Vector3d centre;
  double radius = 0.1;
  int material = 0;
};

/// Vertical cylinder with flat caps.
struct Cylinder {
  double cx = 0.0, cy = 0.0, z0 = 0.0, z1 = 1.0, radius = 0.1;
  Eigen::Vector3d bound_centre;
  double bound_radius = 0.0;
  int material = 0;
};

}  // namespace slamadapt::runtime::detail

namespace slamadapt::runtime {

struct SyntheticScene::Impl {
  Eigen::Vector3d room;  ///< room is [0, room.x] x [0, room.y] x [0, room.z]
  Eigen::Vector3d light; ///< point light position
  std::vector<detail::Material> materials;
  int floor_material = 0, ceiling_material = 0, wall_material[4] = {0, 0, 0, 0};
  std::vector<detail::Box> boxes;
  std::vector<detail::Sphere> spheres;
  std::vector<detail::Cylinder> cylinders;
};

}  // namespace slamadapt::runtime

namespace slamadapt::runtime::detail {

/// The nearest surface along a ray: ray parameter t (the point is o + t d), outward unit normal
/// and material index (-1 and t = inf: nothing hit).
struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int material = -1;
};

/// Exact ray cast against the room and every object (synthetic_scene.cpp); `d` need not be unit.
Hit cast(const SyntheticScene::Impl& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d);

}  // namespace slamadapt::runtime::detail
