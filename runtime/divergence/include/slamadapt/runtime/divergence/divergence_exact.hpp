// Exact brute-force reference implementation of every divergence measure: the oracle that tests and
// benchmarks compare the fast engine (divergence.hpp) with. It works straight from the images, in
// double precision, loops over every sphere bin for every normal, and computes logarithms in the KL
// sum itself. It allocates and is slow by design; never use it on the frame path.
//
// It follows the same definitions and the same options (including the normal sampling stride), so
// that fast and exact results agree up to floating-point summation order.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/base/frame.hpp"

namespace slamadapt::runtime::exact {

/// All measures in options.measures but align, for `current` against `reference`. Same statuses,
/// the same depth_valid rule and the same `computed` rules as DivergenceEngine::divergence; align
/// (an iterative estimate, checked against known motions instead) is never in `computed`.
[[nodiscard]] Divergence divergence(const Frame& current,
                                    const Frame& reference,
                                    const DivergenceOptions& options);
/// The same with a motion hint (the flow measure).
[[nodiscard]] Divergence divergence(const Frame& current,
                                    const Frame& reference,
                                    const DivergenceOptions& options,
                                    const MotionHint& hint);

/// The low-resolution level, block by block in double precision (inverse_depth filled).
[[nodiscard]] LowResLevel low_res(const Frame& frame, int factor);

/// Expected flow of `T_ref_cur` over the reference level's pixels, per pixel with Eigen: full-res
/// px.
[[nodiscard]] double expected_flow(const LowResLevel& reference,
                                   const Eigen::Isometry3d& T_ref_cur);

/// Grey-level counts (256) of the pixels with x0 <= x < x1, y0 <= y < y1.
[[nodiscard]] std::vector<double> intensity_histogram(
    const IntensityImage& image, int x0, int y0, int x1, int y1);

/// The exposure-normalised histogram (256 bins, fractional counts) of the whole image.
[[nodiscard]] std::vector<double> exposure_histogram(const IntensityImage& image,
                                                     const DivergenceOptions& options);

/// Unit normals, oriented towards the camera, at the pixels the options sample.
[[nodiscard]] std::vector<Eigen::Vector3d> depth_normals(const DepthImage& depth_m,
                                                         const Intrinsics& intrinsics,
                                                         const DivergenceOptions& options);

/// Soft-binned sphere histogram of `normals`, looping over every bin for every normal.
[[nodiscard]] std::vector<double> sphere_histogram(std::span<const Eigen::Vector3d> normals,
                                                   const SphereBinLayout& layout,
                                                   double alpha_rad);

/// KL(current || reference) of two raw histograms, each smoothed with pseudo-count s per bin.
[[nodiscard]] double smoothed_kl(std::span<const double> current,
                                 std::span<const double> reference,
                                 double s);

/// 1-D earth mover's distance of two raw histograms (normalised first), in bins.
[[nodiscard]] double emd(std::span<const double> current, std::span<const double> reference);

}  // namespace slamadapt::runtime::exact
