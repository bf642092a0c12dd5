// Trajectory metrics exactly as the TUM RGB-D benchmark's tools compute them, plus the cost
// figures (time per frame, peak memory) that the runtime and the DSE report beside them.
//
// - associate():  associate.py — every pair of stamps with |a - (b + offset)| < max_difference is a
//   candidate; candidates are taken greedily by increasing difference (ties by stamp), each stamp at
//   most once; the matches come back sorted by the first stamp.
// - compute_ate(): evaluate_ate.py — positions of the associated poses, rigid alignment of the
//   estimate onto the ground truth in closed form (Eigen::umeyama, no scale: SVD of the
//   cross-covariance with the reflection fix), statistics of the per-pair translational error after alignment.
// - compute_rpe(): evaluate_rpe.py --fixed_delta --delta_unit f — pairs (i, i + delta) of *estimate*
//   poses (sorted by stamp), the ground truth of each found by nearest stamp (TUM's binary search,
//   reproduced as is), a pair dropped when either ground-truth stamp is more than twice the median
//   ground-truth interval away, or when i + delta reaches the last estimate pose (TUM's rule);
//   error E = (est_j^-1 est_i)^-1 (gt_j^-1 gt_i); translational error |t(E)|, rotational error
//   acos((trace R(E) - 1) / 2). All pairs are used (TUM samples when there are more than 10000).
//
// Units: metres, degrees for rotational RPE. Everything here throws MetricsError when the input
// cannot give a result (too few associations), with a message that says what was missing.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::slam {

class MetricsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Summary statistics of a list of errors, as TUM's scripts print them (std is the population
/// standard deviation, numpy's default; median averages the two middle values of an even count).
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
};

/// Statistics of `values` (all zero when empty).
[[nodiscard]] ErrorStats error_stats(std::vector<double> values);

struct AssociationOptions {
  double max_difference_s = 0.02;  ///< associate.py --max_difference
  double offset_s = 0.0;           ///< added to the second list's stamps (associate.py --offset)

  /// Throws MetricsError when max_difference_s is not > 0 or a value is not finite.
  void validate() const;
};

/// One association: indices into the two trajectories passed to associate().
struct Association {
  std::size_t first = 0;
  std::size_t second = 0;
};

/// associate.py on two trajectories. Duplicate stamps within one trajectory behave as in TUM's
/// dictionaries: the last pose with that stamp is the one used.
[[nodiscard]] std::vector<Association> associate(const Trajectory& first, const Trajectory& second,
                                                 const AssociationOptions& options = {});

struct AteOptions {
  AssociationOptions association;  ///< ground truth is "first", the estimate "second"
  /// Throws MetricsError when an option is invalid.
  void validate() const { association.validate(); }
};

struct AteResult {
  ErrorStats translation_m;                ///< after alignment; count = associated pairs
  Eigen::Isometry3d T_gt_est = Eigen::Isometry3d::Identity();  ///< the alignment found
  std::vector<Association> associations;   ///< gt index, estimate index; sorted by gt stamp
  std::vector<double> errors_m;            ///< per association, same order
};

/// evaluate_ate.py: `gt` is the ground truth, `est` the estimate. Throws MetricsError when fewer
/// than 3 poses associate (the alignment is undefined below that).
[[nodiscard]] AteResult compute_ate(const Trajectory& gt, const Trajectory& est,
                                    const AteOptions& options = {});

struct RpeOptions {
  int delta_frames = 1;   ///< evaluate_rpe.py --fixed_delta --delta N --delta_unit f
  double offset_s = 0.0;  ///< evaluate_rpe.py --offset (added to estimate stamps)
  /// Throws MetricsError when delta_frames < 1 or the offset is not finite.
  void validate() const;
};

struct RpePair {
  double t_est_0_s = 0.0, t_est_1_s = 0.0;  ///< estimate stamps of the pair
  double t_gt_0_s = 0.0, t_gt_1_s = 0.0;    ///< ground-truth stamps found for them
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};

struct RpeResult {
  ErrorStats translation_m;
  ErrorStats rotation_deg;
  std::vector<RpePair> pairs;
};

/// evaluate_rpe.py with a fixed delta in frames. Poses without orientation (all-zero quaternion)
/// are skipped as TUM's reader skips them. Throws MetricsError when fewer than 2 pairs remain.
[[nodiscard]] RpeResult compute_rpe(const Trajectory& gt, const Trajectory& est,
                                    const RpeOptions& options = {});

/// Time per frame over a run (milliseconds).
struct FrameTimeStats {
  std::size_t frames = 0;
  double mean_ms = 0.0;
  double median_ms = 0.0;
  double p95_ms = 0.0;   ///< nearest-rank 95th percentile
  double max_ms = 0.0;
  double total_ms = 0.0;
  double fps = 0.0;      ///< frames / total time (0 when no time was measured)
};

/// Summarises per-frame times in milliseconds (zeros when empty).
[[nodiscard]] FrameTimeStats frame_time_stats(std::vector<double> times_ms);

/// Peak resident set size of this process in bytes (VmHWM of /proc/self/status), 0 when the
/// figure is not available (not Linux, /proc not mounted).
[[nodiscard]] std::int64_t peak_memory_bytes();

/// Current resident set size of this process in bytes (VmRSS), 0 when not available.
[[nodiscard]] std::int64_t current_memory_bytes();

}  // namespace slamadapt::slam
