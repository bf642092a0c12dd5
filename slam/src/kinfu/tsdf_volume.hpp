// TSDF voxel grid with fused intensity (internal to the built-in pipeline).
//
// The grid is a cube of `resolution`^3 voxels and `size_m` metres a side in its own frame "vol",
// whose origin is the cube's corner; voxel (x, y, z) has its centre at (i + 0.5) * voxel_m.
// Storage is z-fastest (index = (x * N + y) * N + z) so that fusion walks memory in order.
// Each voxel holds the truncated signed distance normalised by mu (int16, -1..1 -> +-32767),
// its fusion weight and its fused intensity. A voxel with weight 0 was never observed.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "slamadapt/base/frame.hpp"

namespace slamadapt::slam::detail {

struct Voxel {
  std::int16_t tsdf = 32767;  ///< normalised distance * 32767; +1 = free space or unobserved
  std::uint8_t weight = 0;
  std::uint8_t intensity = 0;
};
static_assert(sizeof(Voxel) == 4);

/// Pinhole camera in float for the inner loops.
struct Camera {
  float fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

/// Raycast output: per pixel, row-major, NaN x where there is no surface.
struct ModelView {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> point_vol;   ///< surface point, volume frame
  std::vector<Eigen::Vector3f> normal_vol;  ///< unit normal, volume frame
  std::vector<float> intensity;             ///< fused intensity 0..255 (NaN where no surface)
  std::vector<float> depth_m;               ///< z in the camera frame (0 where no surface)
  void resize(int w, int h);
};

class TsdfVolume {
 public:
  /// Empties the grid (allocates when the resolution changes).
  void reset(int resolution, float size_m);
  /// Resamples the current content into a grid of `resolution` and `size_m` with the same centre,
  /// by trilinear interpolation; distances are re-normalised from `mu_old` to `mu_new`.
  void resample(int resolution, float size_m, float mu_old, float mu_new);
  /// Moves the grid by whole voxels: afterwards voxel v holds what voxel v + `by` held; voxels
  /// that come in from outside are unobserved, what moves out is forgotten. In place, no allocation.
  void shift(const Eigen::Vector3i& by);

  [[nodiscard]] int resolution() const { return n_; }
  [[nodiscard]] float size_m() const { return size_m_; }
  [[nodiscard]] float voxel_m() const { return voxel_m_; }

  /// Fuses a depth image (metres, 0/NaN = none) and its intensity seen from T_vol_cam.
  void integrate(const slamadapt::DepthImage& depth_m, const std::vector<float>& intensity,
                 const Camera& camera, const Eigen::Isometry3f& T_vol_cam, float mu,
                 float depth_cutoff_m, int max_weight);

  /// Raycasts the zero crossing for every pixel of `camera` from T_vol_cam, between near_m and
  /// far_m along the ray. Fills `out` (resized to the camera). `depth_hint` (optional, the
  /// camera's size): a depth image taken at this pose; where it has depth d, the march starts at
  /// z = 0.8 d - 2 mu instead of near_m (skipping most of the free space in front of the surface),
  /// and where it has none the pixel is not raycast (tracking finds no live point to pair there).
  void raycast(const Camera& camera, const Eigen::Isometry3f& T_vol_cam, float mu, float near_m,
               float far_m, ModelView& out, const slamadapt::DepthImage* depth_hint = nullptr) const;

  /// Zero-crossing points (volume frame) with intensity, for export.
  void extract_surface(std::vector<Eigen::Vector3f>& points, std::vector<std::uint8_t>& grey,
                       std::vector<Eigen::Vector3f>& normals) const;

  [[nodiscard]] std::int64_t observed_voxels() const;

 private:
  /// Trilinear tsdf (normalised) and intensity at a volume-frame point in voxel units; false when
  /// a corner is unobserved or outside. `gradient` gets d(tsdf)/d(point) in voxel units.
  bool sample(const Eigen::Vector3f& g, float& tsdf, float& intensity,
              Eigen::Vector3f* gradient) const;

  [[nodiscard]] std::size_t index(int x, int y, int z) const {
    return (std::size_t(x) * std::size_t(n_) + std::size_t(y)) * std::size_t(n_) + std::size_t(z);
  }

  int n_ = 0;
  float size_m_ = 0.0f;
  float voxel_m_ = 0.0f;
  std::vector<Voxel> voxels_;
};

}  // namespace slamadapt::slam::detail
