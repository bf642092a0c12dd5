// Frame stamps as the gate stage sees them: which are usable, which are a jump, and the battery's
// clock (stream time without the jumps). Pure logic, no allocation; owned by the gate thread.
#pragma once

#include <cmath>

namespace slamadapt::runtime::detail {

/// Stamps beyond this (seconds) are no clock a source has: about the year 2286 as Unix time, so
/// 1e12 (milliseconds taken for seconds) and 1e300 are refused.
inline constexpr double kMaxPlausibleStampS = 1e10;

enum class StampVerdict {
  kOk,
  kJump,           ///< usable, but more than max_step_s after the last accepted stamp
  kNotFinite,      ///< NaN or infinite: dropped
  kImplausible,    ///< |t| > kMaxPlausibleStampS: dropped
  kNotIncreasing,  ///< not after the last accepted stamp: dropped
};

[[nodiscard]] constexpr bool is_usable(StampVerdict v) {
  return v == StampVerdict::kOk || v == StampVerdict::kJump;
}

class StampCheck {
 public:
  explicit StampCheck(double max_step_s) : max_step_s_(max_step_s) {}

  /// Judges `t_s` against the last accepted stamp; a usable one becomes the last accepted.
  StampVerdict check(double t_s) {
    if (!std::isfinite(t_s)) return StampVerdict::kNotFinite;
    if (std::fabs(t_s) > kMaxPlausibleStampS) return StampVerdict::kImplausible;
    if (!have_last_) {
      have_last_ = true;
      last_s_ = t_s;
      return StampVerdict::kOk;
    }
    if (!(t_s > last_s_)) return StampVerdict::kNotIncreasing;
    const double step = t_s - last_s_;
    last_s_ = t_s;
    if (step <= max_step_s_) {
      last_step_s_ = step;
      return StampVerdict::kOk;
    }
    // The battery's clock skips the gap but for one nominal step: a paused recording or a clock
    // jump is no time the robot ran on its battery.
    skipped_s_ += step - last_step_s_;
    return StampVerdict::kJump;
  }

  /// Stream time with the jumps taken out: what the battery advances by.
  [[nodiscard]] double battery_time(double t_s) const { return t_s - skipped_s_; }
  [[nodiscard]] double last_s() const { return last_s_; }
  [[nodiscard]] double skipped_s() const { return skipped_s_; }

 private:
  double max_step_s_;
  bool have_last_ = false;
  double last_s_ = 0.0;
  double last_step_s_ = 0.0;
  double skipped_s_ = 0.0;
};

[[nodiscard]] constexpr const char* describe(StampVerdict v) {
  switch (v) {
    case StampVerdict::kOk: return "ok";
    case StampVerdict::kJump: return "jump";
    case StampVerdict::kNotFinite: return "not finite";
    case StampVerdict::kImplausible: return "implausible (|t| > 1e10 s)";
    case StampVerdict::kNotIncreasing: return "not after the last accepted stamp";
  }
  return "?";
}

}  // namespace slamadapt::runtime::detail
