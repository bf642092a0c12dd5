// How the budget gate combines several motion measures into one: with one measure, its value in
// its own units; with several, each divided by its running typical value (an exponential mean,
// rate 0.1: about the last 10 values learned) and the largest ratio taken. A measure without a
// typical value yet, or not measured this frame (nullopt), is left out; NaN when none is left.
// Values are indexed 0..count-1 in the order the gate lists its measures. No allocation.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>

namespace slamadapt::policies {

class MeasureCombiner {
 public:
  static constexpr std::size_t kMaxMeasures = 16;
  /// `count` measures, 1..kMaxMeasures.
  explicit MeasureCombiner(std::size_t count = 1);
  [[nodiscard]] std::size_t count() const { return count_; }
  /// The combined measure of `values` (count() of them; nullopt: not measured, NaN for one).
  [[nodiscard]] double combine(std::span<const std::optional<double>> values) const;
  /// Learns the typical value of each measure from `values` (non-finite and non-positive skipped).
  void learn(std::span<const std::optional<double>> values);

 private:
  std::size_t count_;
  std::array<double, kMaxMeasures> scale_;
};

}  // namespace slamadapt::policies
