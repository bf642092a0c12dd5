// The built-in dense RGB-D SLAM: a KinectFusion-style pipeline on the CPU.
//
// Per frame: downsample by `compute_size_ratio`, optional bilateral filter of depth, a 3-level
// pyramid of vertex and normal maps, projective point-to-plane ICP frame-to-model (against the
// raycast of the TSDF at the last pose) coarse to fine, joined (by default) by a photometric term
// weighted as in ElasticFusion (cost = icp_rgb_weight * E_icp + E_rgb), TSDF fusion of depth and
// intensity, a whole-voxel shift of the volume when the view leaves its centre (Kintinuous-style),
// and raycasting of the model for the next frame. Tracking failure (too few inliers, a
// pose jump, a singular system) is reported as kLost with a note, the pose stays at the last good
// one, and after `lost_frames_before_restart` lost frames in a row the map restarts at the last
// good pose. Parameters and how each one is applied: `kinfu_param_descriptions()`; see docs/slam.md.
//
// Thread-safety: one instance is driven by one thread; work inside a call runs on a TBB arena of
// `threads` threads. `render` is const and may be called between frames from the same thread.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::slam {

/// The built-in pipeline's parameters (the DSE's design space), with defaults and apply modes.
[[nodiscard]] std::vector<ParamDescription> kinfu_param_descriptions();

/// Counters and map facts, for tests, logs and benchmarks.
struct KinfuStats {
  std::int64_t frames = 0;           ///< process() calls
  std::int64_t tracked = 0;          ///< frames that went through ICP
  std::int64_t integrated = 0;       ///< frames fused into the map
  std::int64_t lost = 0;             ///< frames reported kLost
  std::int64_t degraded = 0;         ///< frames reported kDegraded
  std::int64_t rejected = 0;         ///< bad frames (no valid depth, empty image)
  std::int64_t map_restarts = 0;     ///< recoveries that started a new map
  std::int64_t resamples = 0;        ///< volume resamples caused by parameter changes
  std::int64_t volume_shifts = 0;    ///< times the volume moved to follow the camera
  std::int64_t observed_voxels = 0;  ///< voxels with weight > 0 (computed on request)
  double last_inlier_ratio = 0.0;    ///< ICP inliers / valid pixels at the finest level
  double last_icp_rms_m = 0.0;       ///< RMS point-to-plane residual of the inliers
  double last_model_coverage = 0.0;  ///< fraction of valid live pixels landing on the model
};

class KinfuPipeline final : public Pipeline {
 public:
  KinfuPipeline();
  ~KinfuPipeline() override;
  KinfuPipeline(const KinfuPipeline&) = delete;
  KinfuPipeline& operator=(const KinfuPipeline&) = delete;

  [[nodiscard]] std::string name() const override { return "kinfu"; }
  [[nodiscard]] std::vector<ParamDescription> describe_params() const override;
  void start(const ParamSet& params, const Eigen::Isometry3d& T_world_cam0) override;
  [[nodiscard]] TrackResult process(const Frame& frame) override;
  ApplyResult apply_params(const ParamSet& params) override;
  [[nodiscard]] ParamSet params() const override;
  double render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics,
                IntensityImage& intensity, DepthImage& depth_m) const override;
  void export_map(const std::string& ply_path) const override;

  /// Counters; `observed_voxels` is counted by this call (a full pass over the volume).
  [[nodiscard]] KinfuStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A new built-in pipeline (what make_pipeline("kinfu") returns).
[[nodiscard]] std::unique_ptr<Pipeline> make_kinfu_pipeline();

}  // namespace slamadapt::slam
