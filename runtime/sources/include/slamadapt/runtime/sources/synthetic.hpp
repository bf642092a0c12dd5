// Synthetic RGB-D world: a procedural indoor room rendered exactly by ray casting at any pose.
//
// The scene is a room (floor, walls, ceiling) with furniture-like boxes (yawed), spheres and
// vertical cylinders, every surface carrying a solid procedural texture (value-noise fBm, stripes,
// tiles) so that intensity has real detail, lit by a ceiling point light plus ambient (Lambert, no
// shadows). Rendering is exact: depth is the z of the first ray-primitive intersection, computed in
// closed form. An optional Kinect-like noise model perturbs it (see NoiseModel).
//
// Camera trajectories come from presets named after the users in the paper (Saeedi et al. 2017):
//   handheld     slow hand-held sweep (~0.1 m/s, yaw rate up to ~0.4 rad/s, hand tremor), textured office
//   drone        fast flight through clutter (up to ~1.4 m/s, yaw following the velocity, banking)
//   vacuum       ground robot 0.1 m above the floor, straight drives and turns on the spot, large
//                room with plain walls: distant, textureless views (far walls beyond Kinect range)
//   alternating  the handheld path with a time warp: slow for 4 s, then 5x faster for 2 s, repeating
//                (slow on [6k, 6k+4) s, fast on [6k+4, 6k+6) s, k = 0, 1, ...)
// The scene and the trajectory are functions of (preset, seed) only; noise is a function of
// (seed, frame index, pixel): the same seed gives the same frames on any thread count.
//
// Camera frame: x right, y down, z forward (depth). World frame: z up, floor at z = 0.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "slamadapt/base/frame.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

enum class SyntheticPreset { kHandheld, kDrone, kVacuum, kAlternating };

[[nodiscard]] std::optional<SyntheticPreset> parse_synthetic_preset(std::string_view name);
[[nodiscard]] std::string_view to_string(SyntheticPreset preset);

/// Kinect-v1-like sensor noise. Defaults follow Nguyen, Izadi, Lovell (3DIMPVT 2012) for the axial
/// noise and Khoshelham, Elberink (Sensors 2012) for the disparity quantisation.
struct NoiseModel {
  double sigma_z_base_m = 0.0012;      ///< axial sigma(z) = base + quad * (z - 0.4)^2
  double sigma_z_quad_per_m = 0.0019;  ///< (per metre: the term is in m for z in m)
  /// Depth is quantised in inverse depth (disparity): step in 1/z, so the depth step is ~ q z^2
  /// (2.85 mm at 1 m, 4.6 cm at 4 m).
  double inverse_depth_step_per_m = 0.00285;
  double min_range_m = 0.4;   ///< nearer: no measurement
  double max_range_m = 5.0;   ///< farther: no measurement
  /// Grazing angles: no measurement where the angle between the ray and the surface normal exceeds
  /// `grazing_drop_deg`; between `grazing_start_deg` and it, dropped with linearly rising probability.
  double grazing_start_deg = 70.0;
  double grazing_drop_deg = 82.0;
  /// Edges: no measurement where a 4-neighbour's depth differs by more than this fraction of z
  /// (the Kinect's shadow and flying-pixel filter at depth discontinuities).
  double edge_relative_jump = 0.04;
  double intensity_sigma = 2.0;  ///< grey levels, Gaussian, per colour channel

  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct RenderOptions {
  int width = 320;
  int height = 240;
  bool colour = true;  ///< fill Frame::colour (intensity is always filled)
  bool noise = false;  ///< apply `noise_model`; off = exact depth and noise-free intensity
  NoiseModel noise_model;
  std::uint64_t noise_seed = 0;  ///< noise is a function of (noise_seed, pixel): vary it per frame
  /// Parallelise rows with TBB (false: render on the calling thread only).
  bool parallel = true;

  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// An immutable procedural scene; cheap to copy (shared), safe to render from several threads.
class SyntheticScene {
 public:
  /// The scene of a preset (room size, object count, materials) laid out by `seed`, keeping the
  /// preset's camera trajectory for that seed clear of objects.
  [[nodiscard]] static SyntheticScene generate(SyntheticPreset preset, std::uint64_t seed);

  /// Renders the view from camera pose T_world_cam (camera-to-world) with pinhole `intrinsics`
  /// into `out` (images resized to options.width x options.height; buffers reused). Sets
  /// out.intrinsics and out.T_world_cam_gt; leaves t_s and index alone. Pixels whose ray escapes
  /// (cannot happen from inside the room) get depth 0.
  void render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics, Frame& out,
              const RenderOptions& options = {}) const;

  /// Distance of the exact first hit along the ray origin + t * direction (t > 0), in units of
  /// |direction|; nullopt when nothing is hit.
  [[nodiscard]] std::optional<double> cast_ray(const Eigen::Vector3d& origin_world,
                                               const Eigen::Vector3d& direction_world) const;

  /// Signed distance from p to the nearest surface (> 0 in free space inside the room), computed
  /// from the primitives' closed-form distance functions, independently of the ray caster.
  [[nodiscard]] double signed_distance(const Eigen::Vector3d& p_world) const;

  /// Room extent: the free space is inside [0, size.x] x [0, size.y] x [0, size.z] minus objects.
  [[nodiscard]] Eigen::Vector3d room_size_m() const;
  [[nodiscard]] int object_count() const;

  struct Impl;

 private:
  explicit SyntheticScene(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

/// The camera trajectory of a preset: a smooth (piecewise smooth for vacuum) function of time.
class SyntheticTrajectory {
 public:
  SyntheticTrajectory(SyntheticPreset preset, std::uint64_t seed);
  /// Camera-to-world pose at time t_s >= 0.
  [[nodiscard]] Eigen::Isometry3d T_world_cam(double t_s) const;
  /// The trajectory repeats with this period (seconds); objects are kept clear of one period.
  [[nodiscard]] double period_s() const;
  [[nodiscard]] SyntheticPreset preset() const { return preset_; }

  struct Impl;

 private:
  SyntheticPreset preset_;
  std::shared_ptr<const Impl> impl_;
};

struct SyntheticOptions {
  SyntheticPreset preset = SyntheticPreset::kHandheld;
  std::uint64_t seed = 1;
  int width = 320;        ///< 640x480 on request; intrinsics are 525 px focal at 640 wide, scaled
  int height = 240;
  std::int64_t frames = 300;  ///< stream length (10 s at 30 Hz)
  double rate_hz = 30.0;      ///< frame k has t_s = k / rate_hz
  bool noise = true;          ///< Kinect-like noise on (default) or off (exact frames)
  bool colour = true;
  NoiseModel noise_model;

  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// A FrameSource over the scene along the preset's trajectory, with ground truth on every frame.
[[nodiscard]] std::unique_ptr<FrameSource> make_synthetic_source(const SyntheticOptions& options);

}  // namespace slamadapt::runtime
