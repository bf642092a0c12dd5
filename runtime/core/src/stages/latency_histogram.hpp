// Constant-memory distribution of a positive quantity (milliseconds): log-spaced bins, so a long run
// keeps its memory flat and recording a sample never allocates.
//
// Bin i covers [lo * r^i, lo * r^(i+1)) with r = 1.01 and lo = 1e-4 ms; values below lo land in bin
// 0, above the last edge in the last bin. A quantile is reported as the upper edge of the bin that
// holds the nearest-rank sample, so it over-states the exact quantile by less than 1 % (plus lo).
// Mean, total and max are exact.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "slamadapt/runtime/core/runtime.hpp"

namespace slamadapt::runtime::detail {

class LatencyHistogram {
 public:
  static constexpr double kLowestMs = 1e-4;
  static constexpr double kRatio = 1.01;
  static constexpr std::size_t kBins = 2400;  // up to 1e-4 * 1.01^2400 ~ 2.3e6 ms

  void add(double ms) {
    if (!(ms >= 0.0) || !std::isfinite(ms)) return;
    ++count_;
    total_ += ms;
    max_ = std::max(max_, ms);
    ++bins_[bin_of(ms)];
  }

  [[nodiscard]] std::size_t count() const { return count_; }

  /// Nearest-rank quantile q in (0, 1] (upper bin edge; see the top of the file). 0 when empty.
  [[nodiscard]] double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += bins_[i];
      if (seen >= std::max<std::uint64_t>(rank, 1)) {
        return std::min(max_, kLowestMs * std::pow(kRatio, static_cast<double>(i + 1)));
      }
    }
    return max_;
  }

  [[nodiscard]] LatencyStats stats() const {
    LatencyStats s;
    s.count = count_;
    if (count_ == 0) return s;
    s.total_ms = total_;
    s.mean_ms = total_ / static_cast<double>(count_);
    s.p50_ms = quantile(0.5);
    s.p99_ms = quantile(0.99);
    s.max_ms = max_;
    return s;
  }

 private:
  static std::size_t bin_of(double ms) {
    if (ms <= kLowestMs) return 0;
    const double i = std::floor(std::log(ms / kLowestMs) / std::log(kRatio));
    return std::min(kBins - 1, static_cast<std::size_t>(i));
  }

  std::array<std::uint64_t, kBins> bins_{};
  std::size_t count_ = 0;
  double total_ = 0.0;
  double max_ = 0.0;
};

}  // namespace slamadapt::runtime::detail
