// Tracking guard: closes the loop from SLAM's tracking quality back into the frame gate. SLAM
// reports {inlier_fraction, residual_m, lost} per processed frame; the gate asks for advice
// {force_keep, tau_scale, reason} per received frame. Hard trouble (lost, inlier_fraction <
// min_inlier_fraction, residual_m > max_residual_m) forces the next hold_frames frames; an early
// warning (inlier_fraction < (1 - inlier_drop_fraction) * its running mean) scales tau by
// soft_tau_scale for soft_hold_frames frames. Each bad report re-arms its hold, a good one does not
// cut it short; force wins over the scale. After max_hold_frames guarded frames in a row the guard
// is silent for backoff_frames (kBackoff). NaN or out-of-range values take no part: a pipeline that
// reports nothing makes the guard a no-op. Holds count received frames (advise() calls).
// Pure logic: report() and advise() neither allocate nor throw. One thread: a report from the SLAM
// thread must be handed to the thread that owns the guard and the gate. Method: docs/policies.md,
// "Closed loop from SLAM" (under "Budget mode").
#pragma once

#include <cstdint>
#include <limits>

namespace slamadapt::policies {

/// What SLAM says about one processed frame. NaN: not measured.
struct TrackingQuality {
  double inlier_fraction = std::numeric_limits<double>::quiet_NaN();  ///< in [0, 1]
  double residual_m = std::numeric_limits<double>::quiet_NaN();  ///< >= 0, e.g. ICP RMS, metres
  bool lost = false;                                             ///< tracking failed
};

/// Why the guard advises what it does.
enum class GuardReason {
  kNone,          ///< no trouble: {false, 1}
  kLost,          ///< hold after a lost report: force_keep
  kLowInliers,    ///< hold after inlier_fraction < min_inlier_fraction: force_keep
  kHighResidual,  ///< hold after residual_m > max_residual_m: force_keep
  kInlierDrop,    ///< hold after a fast fall of the inlier fraction: tau_scale = soft_tau_scale
  kBackoff,       ///< duty limit reached: silent although a hold is armed
};

/// Stable lower-case name ("none", "lost", "low_inliers", "high_residual", "inlier_drop",
/// "backoff").
[[nodiscard]] const char* to_string(GuardReason reason);

/// What the gate does with a frame because of tracking (fields named like BudgetInput's).
struct GuardAdvice {
  bool force_keep = false;  ///< keep this frame whatever the measure
  double tau_scale = 1.0;   ///< multiply tau by this, in (0, 1]
  GuardReason reason = GuardReason::kNone;
};

struct TrackingGuardOptions {
  /// Hard trouble below this inlier fraction, in [0, 1]; 0 disables. 0.3 is the built-in KinFu's
  /// degraded_inlier_ratio.
  double min_inlier_fraction = 0.3;
  /// Hard trouble above this residual (metres, > 0; +inf, the default, disables): a residual's
  /// scale belongs to the pipeline (KinFu's ICP RMS is bounded by its own distance threshold), so
  /// no default fits all.
  double max_residual_m = std::numeric_limits<double>::infinity();
  /// Early warning when the inlier fraction falls below (1 - this) * its running mean, in (0, 1];
  /// 1 disables. 0.3: a fall from 0.8 to below 0.56.
  double inlier_drop_fraction = 0.3;
  /// Time constant of the running mean, in reports (>= 1; weight 1 / mean_reports per report).
  /// Updated after each test with the finite inlier fraction of every non-lost report, so a fall
  /// is judged against the level before it.
  double mean_reports = 10.0;
  /// Reports needed before the early warning is armed (>= 1).
  int min_reports_for_drop = 5;

  /// Frames kept after hard trouble (>= 1); 5 = KinFu's lost_frames_before_restart.
  int hold_frames = 5;
  /// Frames with tau scaled after an early warning (>= 1).
  int soft_hold_frames = 10;
  /// tau multiplier during a soft hold, in (0, 1].
  double soft_tau_scale = 0.5;
  /// Duty limit: guarded frames in a row before backing off (0: no limit), and the frames of
  /// silence after it (>= 1 when the limit is on). 60 and 30: at most 2/3 of the frames, 2 s at a
  /// time at 30 Hz.
  int max_hold_frames = 60;
  int backoff_frames = 30;

  /// Throws std::invalid_argument naming every broken field.
  void validate() const;
};

class TrackingGuard {
 public:
  /// Throws std::invalid_argument (TrackingGuardOptions::validate) when `options` are invalid.
  explicit TrackingGuard(const TrackingGuardOptions& options);

  /// Takes SLAM's quality of one processed frame. No allocation, no throw.
  void report(const TrackingQuality& quality) noexcept;

  /// Advice for the next received frame; counts it against the holds. No allocation, no throw.
  [[nodiscard]] GuardAdvice advise() noexcept;

  /// Forgets holds, the running mean and the duty state (e.g. after a SLAM re-init).
  void reset() noexcept;

  /// Running mean of the inlier fraction; NaN before the first finite inlier fraction.
  [[nodiscard]] double inlier_mean() const noexcept;
  [[nodiscard]] const TrackingGuardOptions& options() const noexcept { return options_; }

  /// Counters since construction or reset().
  [[nodiscard]] std::int64_t reports() const noexcept { return reports_; }
  [[nodiscard]] std::int64_t forced_frames() const noexcept { return forced_frames_; }
  [[nodiscard]] std::int64_t scaled_frames() const noexcept { return scaled_frames_; }
  [[nodiscard]] std::int64_t backoff_frames() const noexcept { return backoff_count_; }

 private:
  TrackingGuardOptions options_;
  double mean_ = 0.0;
  std::int64_t mean_count_ = 0;
  int force_left_ = 0;
  GuardReason force_reason_ = GuardReason::kNone;
  int soft_left_ = 0;
  int run_ = 0;  ///< guarded frames in a row
  int backoff_left_ = 0;
  std::int64_t reports_ = 0;
  std::int64_t forced_frames_ = 0;
  std::int64_t scaled_frames_ = 0;
  std::int64_t backoff_count_ = 0;
};

}  // namespace slamadapt::policies
