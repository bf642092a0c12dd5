// Summary statistics of a series (divergence over a stream) and rank correlation, for dataset
// difficulty (Table I of the paper), the MS parameters of a DSE sample, and the analysis that asks
// which divergence statistic predicts tracking error.
//
// Conventions (fixed, so that figures from different tools agree):
// - variance is the population variance (divide by n), as Table I reports the spread of the
//   sequence itself, not an estimate of a wider population;
// - percentiles interpolate linearly between order statistics (numpy's default, "type 7"):
//   p-th percentile = x[(n-1) p / 100] with linear interpolation between neighbours;
// - non-finite values are not part of the series: they are counted in `non_finite` and skipped.
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace slamadapt::profiles {

struct SeriesStats {
  std::size_t count = 0;       ///< finite values summarised
  std::size_t non_finite = 0;  ///< NaN/inf values skipped
  double max = std::numeric_limits<double>::quiet_NaN();  ///< NaN when count == 0
  double mean = std::numeric_limits<double>::quiet_NaN();
  double variance = std::numeric_limits<double>::quiet_NaN();  ///< population variance
  double p50 = std::numeric_limits<double>::quiet_NaN();
  double p95 = std::numeric_limits<double>::quiet_NaN();
  double p99 = std::numeric_limits<double>::quiet_NaN();
};

/// Statistics of `values` (see the header comment for the conventions).
[[nodiscard]] SeriesStats summarize(std::span<const double> values);

/// Linear-interpolation percentile (0 <= p <= 100) of `sorted` (ascending, finite, non-empty).
[[nodiscard]] double percentile_sorted(std::span<const double> sorted, double p);

/// The statistic names of SeriesStats that can serve as an MS bound, in column order:
/// "max", "mean", "p50", "p95", "p99".
[[nodiscard]] const std::vector<std::string>& bound_statistic_names();
/// The value of the statistic called `name` (one of bound_statistic_names(), or "variance").
/// Throws std::invalid_argument for another name.
[[nodiscard]] double statistic(const SeriesStats& stats, const std::string& name);

/// Ranks with ties given their average rank (1-based), as Spearman's coefficient needs.
[[nodiscard]] std::vector<double> average_ranks(std::span<const double> values);

/// Spearman's rank correlation of paired samples (Pearson correlation of average ranks).
/// NaN when fewer than 3 pairs or when either side is constant. Pairs with a non-finite value on
/// either side are skipped.
[[nodiscard]] double spearman(std::span<const double> x, std::span<const double> y);

}  // namespace slamadapt::profiles
