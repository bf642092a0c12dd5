// From DSE results to a profile file (profile_file.hpp) and to the numbers docs/dse.md reports:
// the non-dominated front with the MS bound each point was measured at, hypervolume for comparing
// samplers, and the rank correlation between divergence statistics and ATE.
#pragma once

#include <limits>
#include <span>
#include <string>
#include <vector>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles {

/// The profile-file metric name of an objective ("ate_m", "time_per_frame_ms", "memory_mb",
/// "energy_j_per_frame").
[[nodiscard]] std::string objective_metric(Objective objective);

/// When a window counts as tracked: no frame lost in it, at least 2 kept frames with ground truth,
/// and its relative pose error within the application's target. Defaults: 1 s windows of
/// fr1_rpy-like hand-held motion (docs/dse.md "Bounds from windows" says how they were chosen).
struct WindowTarget {
  double max_rpe_m = 0.05;    ///< translation error over the window, m (> 0)
  double max_rpe_deg = 5.0;   ///< rotation error over the window, degrees (> 0)
};
[[nodiscard]] bool window_tracked(const WindowRecord& window, const WindowTarget& target);

/// A sample's window bound in `measure` / `spec` (one of window_statistic_candidates()): the
/// nearest-rank `bound_quantile` of the windows' statistic over the windows it tracked. NaN when it
/// tracked none (or the statistic was not recorded).
[[nodiscard]] double window_bound(const SampleRecord& record, const std::string& measure,
                                  policies::DivergenceStride stride,
                                  const policies::StatisticSpec& spec, double bound_quantile,
                                  const WindowTarget& target);

/// Spearman correlation of one measure/statistic with window error, over the windows (with a
/// statistic value and an error) of the successful records.
struct WindowCorrelation {
  std::string measure;
  policies::DivergenceStride stride = policies::DivergenceStride::kKept;
  std::string statistic;     ///< StatisticSpec::name()
  std::size_t windows = 0;   ///< pairs used (rpe_m)
  double rho_rpe_m = std::numeric_limits<double>::quiet_NaN();
  double rho_rpe_deg = std::numeric_limits<double>::quiet_NaN();
  /// Spearman with "not tracked" (1) vs tracked (0): does the statistic rank the failures high?
  double rho_untracked = std::numeric_limits<double>::quiet_NaN();
};
/// One row per window_strides() x measure x window_statistic_candidates(), in that order.
[[nodiscard]] std::vector<WindowCorrelation> window_rank_correlations(
    std::span<const SampleRecord> records, const std::vector<std::string>& measures,
    const WindowTarget& target);

struct FrontOptions {
  std::string pipeline;                   ///< Pipeline::name()
  std::vector<Objective> objectives{Objective::kAte, Objective::kTime};
  /// Divergence measures (results-file names) and statistic the MS bounds are taken from.
  std::string intensity_measure = "intensity_kl";
  std::string depth_measure = "depth_kl";
  /// Whole-stream bounds: max | mean | p50 | p95 | p99 of the stream's divergence. "window": window
  /// bounds (window_bound with the options below); the file's divergence section then records
  /// measure, stride kept, `window_statistic`, `window_s` and `bound_quantile`.
  std::string statistic = "max";
  policies::StatisticSpec window_statistic;  ///< "window": one of window_statistic_candidates()
  policies::DivergenceStride stride = policies::DivergenceStride::kKept;  ///< "window"
  double bound_quantile = 0.9;               ///< "window": in (0, 1]
  double window_s = 1.0;                     ///< "window": the window length the records used
  WindowTarget target;                       ///< "window": when a window counts as tracked
  Provenance provenance;
  /// Throws DseError for an unknown statistic or an empty pipeline name.
  void validate() const;
};

/// The non-dominated successful records as a profile file: one profile per front member (ordered
/// by time per frame, fastest first), named "dse<id>-k<keep_every>", with its full parameter set,
/// its MS bound (the chosen statistic of the stream it got) and all its metrics. Throws DseError
/// when no record succeeded.
[[nodiscard]] ProfileFile front_profile_file(std::span<const SampleRecord> records,
                                             const FrontOptions& options);

/// A reference point and per-objective scale for comparing hypervolumes of several runs: objectives
/// are normalised to [0, 1] by the min and max over all given runs' successful records, and the
/// reference is 1.1 in every normalised coordinate.
struct HypervolumeFrame {
  std::vector<double> min;
  std::vector<double> max;
};
[[nodiscard]] HypervolumeFrame hypervolume_frame(
    const std::vector<std::span<const SampleRecord>>& runs, std::span<const Objective> objectives);
/// Normalised hypervolume of one run's successful records (the first `first_n` by id; all when
/// first_n < 0), in the frame.
[[nodiscard]] double normalised_hypervolume(std::span<const SampleRecord> records,
                                            std::span<const Objective> objectives,
                                            const HypervolumeFrame& frame,
                                            std::ptrdiff_t first_n = -1);

/// Spearman correlation between a divergence statistic of the stream and ATE over the successful
/// records `records[i]` (i in `which`; all when empty).
[[nodiscard]] double ate_rank_correlation(std::span<const SampleRecord> records,
                                          const std::string& measure,
                                          const std::string& statistic,
                                          std::span<const std::size_t> which = {});

}  // namespace slamadapt::profiles
