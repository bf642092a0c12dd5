#include "slamadapt/profiles/dse_stats.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace slamadapt::profiles {

double percentile_sorted(std::span<const double> sorted, double p) {
  assert(!sorted.empty() && p >= 0.0 && p <= 100.0);
  const double position = (static_cast<double>(sorted.size()) - 1.0) * p / 100.0;
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double fraction = position - static_cast<double>(below);
  return sorted[below] + (sorted[above] - sorted[below]) * fraction;
}

SeriesStats summarize(std::span<const double> values) {
  SeriesStats stats;
  std::vector<double> finite;
  finite.reserve(values.size());
  for (double v : values) {
    if (std::isfinite(v)) {
      finite.push_back(v);
    } else {
      ++stats.non_finite;
    }
  }
  stats.count = finite.size();
  if (finite.empty()) return stats;
  std::sort(finite.begin(), finite.end());
  const double n = static_cast<double>(finite.size());
  stats.max = finite.back();
  stats.mean = std::accumulate(finite.begin(), finite.end(), 0.0) / n;
  double sum_sq = 0.0;
  for (double v : finite) sum_sq += (v - stats.mean) * (v - stats.mean);
  stats.variance = sum_sq / n;
  stats.p50 = percentile_sorted(finite, 50.0);
  stats.p95 = percentile_sorted(finite, 95.0);
  stats.p99 = percentile_sorted(finite, 99.0);
  return stats;
}

const std::vector<std::string>& bound_statistic_names() {
  static const std::vector<std::string> names = {"max", "mean", "p50", "p95", "p99"};
  return names;
}

double statistic(const SeriesStats& stats, const std::string& name) {
  if (name == "max") return stats.max;
  if (name == "mean") return stats.mean;
  if (name == "variance") return stats.variance;
  if (name == "p50") return stats.p50;
  if (name == "p95") return stats.p95;
  if (name == "p99") return stats.p99;
  throw std::invalid_argument("unknown statistic '" + name +
                              "' (expected max, mean, variance, p50, p95 or p99)");
}

std::vector<double> average_ranks(std::span<const double> values) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  std::size_t i = 0;
  while (i < order.size()) {
    std::size_t j = i;
    while (j + 1 < order.size() && values[order[j + 1]] == values[order[i]]) ++j;
    const double rank = (static_cast<double>(i + j) / 2.0) + 1.0;  // average of ranks i+1..j+1
    for (std::size_t k = i; k <= j; ++k) ranks[order[k]] = rank;
    i = j + 1;
  }
  return ranks;
}

double spearman(std::span<const double> x, std::span<const double> y) {
  assert(x.size() == y.size());
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      xs.push_back(x[i]);
      ys.push_back(y[i]);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (xs.size() < 3) return nan;
  const std::vector<double> rx = average_ranks(xs);
  const std::vector<double> ry = average_ranks(ys);
  const double n = static_cast<double>(rx.size());
  const double mx = std::accumulate(rx.begin(), rx.end(), 0.0) / n;
  const double my = std::accumulate(ry.begin(), ry.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my);
    sxx += (rx[i] - mx) * (rx[i] - mx);
    syy += (ry[i] - my) * (ry[i] - my);
  }
  if (sxx == 0.0 || syy == 0.0) return nan;
  return sxy / std::sqrt(sxx * syy);
}

}  // namespace slamadapt::profiles
