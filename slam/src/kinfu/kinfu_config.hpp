// The built-in pipeline's parameters as typed values (internal).
//
// Every parameter is described once, in the table of kinfu_params.cpp: its name, the member of
// KinfuConfig that holds it, default, range, apply mode, unit and help text. The defaults, the
// reading of a ParamSet, the ParamSet of a configuration and kinfu_param_descriptions() are all
// derived from that table; adding a parameter means a member here and one row there.
#pragma once

#include <algorithm>

#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::slam::detail {

/// Pyramid levels of ICP (0 = finest, the input after compute_size_ratio).
inline constexpr int kLevels = 3;

/// What the per-frame code reads. Units and meanings: the help text of each parameter
/// (kinfu_param_descriptions()). The members carry no defaults of their own: a value-initialised
/// KinfuConfig is all zero and not a valid configuration; use defaults() or from().
struct KinfuConfig {
  int compute_size_ratio{};
  int volume_resolution{};
  double volume_size_m{};
  double mu_m{};
  double icp_threshold{};
  int icp_iterations_l0{};
  int icp_iterations_l1{};
  int icp_iterations_l2{};
  int tracking_rate{};
  int integration_rate{};
  double depth_cutoff_m{};
  bool photometric{};
  double icp_rgb_weight{};
  bool bilateral_filter{};
  double icp_distance_threshold_m{};
  int max_weight{};
  int threads{};
  double degraded_inlier_ratio{};
  double lost_inlier_ratio{};
  double max_pose_jump_m{};
  double max_pose_jump_deg{};
  int lost_frames_before_restart{};
  bool volume_shift{};

  /// ICP iterations at pyramid `level` (0..kLevels-1).
  [[nodiscard]] int icp_iterations(int level) const {
    return level == 0 ? icp_iterations_l0 : level == 1 ? icp_iterations_l1 : icp_iterations_l2;
  }

  /// Every parameter at its default.
  [[nodiscard]] static KinfuConfig defaults();
  /// The values of a complete, validated set (merge_params over default_params). Throws ParamError
  /// ("parameter 'x' is not set" / "is not an integer" ...) when a name is missing or mistyped.
  [[nodiscard]] static KinfuConfig from(const ParamSet& params);
  /// The set holding these values (integers as std::int64_t, reals as double).
  [[nodiscard]] ParamSet to_params() const;
};

/// The truncation distance in use: the `mu` parameter, but at least two voxels. With less, the
/// zero crossing often falls between an observed voxel and an unobserved one behind the surface
/// (fusion skips voxels more than mu behind it), and the raycast misses the surface.
[[nodiscard]] inline float effective_mu(const KinfuConfig& c) {
  return float(std::max(c.mu_m, 2.0 * c.volume_size_m / double(c.volume_resolution)));
}

}  // namespace slamadapt::slam::detail
