// The divergence statistic: what the profile switcher compares with a profile's MS bound at run
// time, and what the DSE measures the bounds in. One definition for both, so that a bound and the
// value compared with it are the same quantity. A profile file records its three parts: the
// measure (intensity_kl, emd, ... for M_I; depth_kl for M_D), the stride (DivergenceStride) and
// the statistic (StatisticSpec) over the per-kept-frame values d_n:
//   kRaw             s_n = d_n;
//   kWindowQuantile  s_n = the nearest-rank `quantile` of the last `window_frames` values (the
//                    ceil(q * m)-th smallest of the m non-NaN ones; NaN when all are NaN; fewer
//                    than W at the start).
// s_n is in the measure's units. RunningStatistic uses a fixed ring buffer: push() neither
// allocates nor throws (frame path); one instance per series, one thread. Method: docs/policies.md,
// "Which divergence statistic drives it"; bounds: docs/dse.md, "Bounds from windows".
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "slamadapt/policies/types.hpp"

namespace slamadapt::policies {

/// Which divergence of the kept frames is compared with the bounds.
enum class DivergenceStatistic {
  kRaw,             ///< each kept frame's own divergence (the paper's max rule, frame by frame)
  kWindowQuantile,  ///< per component, the `quantile` of the last `window_frames` kept frames
};
/// "raw", "window_quantile"; parse also takes "quantile" (`run --switch-statistic`).
[[nodiscard]] const char* to_string(DivergenceStatistic statistic);
[[nodiscard]] std::optional<DivergenceStatistic> parse_divergence_statistic(std::string_view name);

/// Which frame a kept frame's divergence is taken against.
enum class DivergenceStride {
  kKept,         ///< the previous kept frame (the gate's reference): what SLAM sees change
  kConsecutive,  ///< the previous input frame, kept or not
};
/// "kept", "consecutive".
[[nodiscard]] const char* to_string(DivergenceStride stride);
[[nodiscard]] std::optional<DivergenceStride> parse_divergence_stride(std::string_view name);
inline constexpr const char* kDivergenceStatisticNames = "raw or quantile";
inline constexpr const char* kDivergenceStrideNames = "kept or consecutive";

/// The largest window RunningStatistic holds.
inline constexpr int kMaxStatisticWindow = 64;

struct StatisticSpec {
  /// Default: the second largest of the last 5 kept frames (nearest-rank 0.75 quantile of 5), so a
  /// single auto-exposure spike does not count, two within five kept frames do.
  DivergenceStatistic statistic = DivergenceStatistic::kWindowQuantile;
  int window_frames = 5;   ///< 1..kMaxStatisticWindow (kWindowQuantile)
  double quantile = 0.75;  ///< in (0, 1]; nearest rank (kWindowQuantile)

  /// "", or one line per broken rule, each naming `prefix`.field.
  [[nodiscard]] std::string problems(const std::string& prefix) const;
  /// Throws std::invalid_argument with problems("StatisticSpec").
  void validate() const;
  /// "raw", or "q0.75w5" (quantile, window): a short name for tables and results-file columns.
  [[nodiscard]] std::string name() const;
  /// Parses name() ("raw", "qQwN"); nullopt when it is not one or out of range.
  [[nodiscard]] static std::optional<StatisticSpec> parse(std::string_view name);
  /// Equal as statistics: kRaw ignores window and quantile.
  [[nodiscard]] bool same_as(const StatisticSpec& other) const;
  bool operator==(const StatisticSpec&) const = default;
};

/// s_n of one scalar series (see the top of this file). No allocation after construction.
class RunningStatistic {
 public:
  /// Throws std::invalid_argument when `spec` is invalid.
  explicit RunningStatistic(const StatisticSpec& spec);
  /// Adds d_n (NaN: not measured, kept in the window as missing) and returns s_n. No throw.
  double push(double value) noexcept;
  /// s_n after the last push (NaN before the first).
  [[nodiscard]] double value() const noexcept { return value_; }
  /// Forgets every value.
  void reset() noexcept;
  [[nodiscard]] const StatisticSpec& spec() const noexcept { return spec_; }

 private:
  [[nodiscard]] double window_quantile() const noexcept;
  StatisticSpec spec_;
  std::array<double, kMaxStatisticWindow> ring_{};
  std::size_t next_ = 0;
  std::size_t size_ = 0;
  double value_;
};

/// RunningStatistic per component of a Divergence (what the switcher holds).
class DivergenceTracker {
 public:
  explicit DivergenceTracker(const StatisticSpec& spec) : intensity_(spec), depth_(spec) {}
  Divergence push(const Divergence& d) noexcept {
    return Divergence{intensity_.push(d.intensity), depth_.push(d.depth)};
  }
  [[nodiscard]] Divergence value() const noexcept {
    return Divergence{intensity_.value(), depth_.value()};
  }
  void reset() noexcept {
    intensity_.reset();
    depth_.reset();
  }

 private:
  RunningStatistic intensity_;
  RunningStatistic depth_;
};

}  // namespace slamadapt::policies
