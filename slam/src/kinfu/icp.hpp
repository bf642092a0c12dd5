// Frame-to-model tracking of the built-in pipeline (internal): projective point-to-plane ICP of the
// live pyramid against the raycast model, coarse to fine, optionally joined by a photometric term
// weighted as in ElasticFusion (cost = icp_rgb_weight * E_icp + E_rgb).
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "kinfu_config.hpp"
#include "preprocess.hpp"

namespace slamadapt::slam::detail {

/// What tracking one frame found. The statistics come from the last linearisation at the finest
/// level (pyramid level 0).
struct TrackOutcome {
  Eigen::Isometry3f T_vol_cam = Eigen::Isometry3f::Identity();  ///< the estimate
  double inlier_ratio = 0.0;  ///< ICP inliers / valid live pixels; 0 when not measured
  double rms_m = 0.0;         ///< RMS point-to-plane residual of the inliers; 0 without inliers
  double coverage = 0.0;      ///< valid live pixels landing on a model surface / valid live pixels
  int inliers = 0;            ///< ICP inliers
  bool measured = false;      ///< the statistics above were measured (the finest level was reached)
  bool solved = true;         ///< false: too few correspondences, or a singular or non-finite step
};

/// Tracks the live frame (`live`, camera frame) against the model (`model`, raycast at
/// `T_vol_model`) starting from `T_init` (live camera in the volume frame). Runs its reductions on
/// the calling TBB arena. Iterations per level, the stop threshold, the correspondence distance
/// and the photometric term come from `config`.
[[nodiscard]] TrackOutcome track_frame_to_model(const std::array<LiveLevel, kLevels>& live,
                                                const std::array<ModelLevel, kLevels>& model,
                                                const Eigen::Isometry3f& T_vol_model,
                                                const KinfuConfig& config,
                                                const Eigen::Isometry3f& T_init);

}  // namespace slamadapt::slam::detail
