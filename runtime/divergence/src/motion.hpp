// Internal: the motion-aware measures of the fast engine, all on the shared low-resolution level
// (LowResLevel) of a frame's signature. low_res.cpp builds the level, motion_measures.cpp holds the
// photometric and geometric residuals and the expected flow, coarse_align.cpp the alignment. None
// of these allocates once the level's buffers have their size; none throws.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "slamadapt/runtime/divergence/divergence.hpp"

namespace slamadapt::runtime::detail {

/// Fills `out` with the block means of `grey` and `depth_m` (empty depth: no depth anywhere).
/// `inverse_depth` is filled only when `with_inverse_depth` (flow and align need it); allow_avx2 as
/// DivergenceOptions::use_avx2; `grey_columns` is row scratch owned by the signature.
void build_low_res(const IntensityImage& grey,
                   const DepthImage& depth_m,
                   const Intrinsics& intrinsics,
                   int factor,
                   bool with_inverse_depth,
                   bool allow_avx2,
                   std::vector<std::uint16_t>& grey_columns,
                   LowResLevel& out);

struct PhotometricFit {
  double residual = 0.0;  ///< mean |c - (a r + b)|, grey levels
  double gain = 1.0;      ///< a
  double offset = 0.0;    ///< b
  int pixels = 0;         ///< pixels used (unsaturated in both)
};
/// Least-squares fit of cur ~ a ref + b and its mean absolute residual.
[[nodiscard]] PhotometricFit photometric_residual(const LowResLevel& cur,
                                                  const LowResLevel& ref,
                                                  double saturation_margin,
                                                  double max_gain);

struct GeometricChange {
  double mean_relative = 0.0;   ///< mean |z_c - z_r| / z_r
  double moved_fraction = 0.0;  ///< share with |z_c - z_r| > threshold * z_r
  int pixels = 0;               ///< pixels with depth in both
};
[[nodiscard]] GeometricChange geometric_residual(const LowResLevel& cur,
                                                 const LowResLevel& ref,
                                                 double moved_threshold);

/// Mean displacement, in full-resolution pixels, of the reference level's pixels when the camera
/// moves by T_ref_cur (pixels without depth: their point at infinity, i.e. the rotation's flow;
/// points that end up behind the camera are left out). 0 pixels: returns 0.
[[nodiscard]] double expected_flow(const LowResLevel& ref, const Eigen::Isometry3d& T_ref_cur);

/// The motion a hint predicts (T_ref_cur, or the rotation exp([w] dt)), nullopt when it has neither
/// or its values are not finite. `dt_default_s` is used when hint.dt_s <= 0.
[[nodiscard]] std::optional<Eigen::Isometry3d> hinted_motion(const MotionHint& hint,
                                                             double dt_default_s);

/// Fills the alignment's levels: levels[0] from the low-res level (halved when `half`), each
/// further one halving the one before. `levels` has its size (>= 1) already.
void build_align_levels(const LowResLevel& level, bool half, std::vector<AlignLevel>& levels);

struct AlignEstimate {
  Eigen::Isometry3d T_ref_cur = Eigen::Isometry3d::Identity();
  int iterations = 0;  ///< over all levels
  int points = 0;      ///< reference points used in the last iteration
  bool ok = false;
};
/// Coarse-to-fine Gauss-Newton alignment of `cur` to `ref` (levels as built above) from
/// T_ref_cur_start; ok when the finest level had at least `min_points` usable points.
[[nodiscard]] AlignEstimate coarse_align(std::span<const AlignLevel> cur,
                                         std::span<const AlignLevel> ref,
                                         const Eigen::Isometry3d& T_ref_cur_start,
                                         int iterations_per_level,
                                         int min_points);

}  // namespace slamadapt::runtime::detail
