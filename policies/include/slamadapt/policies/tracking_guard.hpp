// Tracking guard: closes the loop from SLAM's tracking quality back into the frame gate
// (DESIGN.md "Frame gate": a closed loop from SLAM's tracking quality, inlier ratio, residual,
// lost).
//
// The SLAM side reports, per processed frame, {inlier_fraction, residual_m, lost}; the gate asks,
// per received frame, for advice {force_keep, tau_scale, reason}. A report is
//
//   hard trouble  when  lost,  or inlier_fraction < min_inlier_fraction,
//                       or residual_m > max_residual_m;
//   an early warning when inlier_fraction < (1 - inlier_drop_fraction) * mean,
//                       mean = running mean of the inlier fraction (exponential, over the last
//                       ~mean_reports non-lost reports; armed after min_reports_for_drop of them).
//
// Hard trouble keeps the next hold_frames received frames whatever tau (force_keep): a tracker
// that is already failing says that the gap between kept frames was too large for it, only denser
// frames help it relocalise, and a motion measure cannot say so (the scene may look calm while ICP
// fails). An early warning lowers tau by soft_tau_scale for the next soft_hold_frames frames: the
// tracker still works, so the gate stays motion-aware and keeps more only where the measure moves
// (densifying in proportion rather than all at once). Each bad report re-arms its hold (not
// cumulative); force wins over the scale, and a report that is both (a fall to below
// min_inlier_fraction) arms both, so the forced frames taper into lowered-tau ones; a good report
// does not cut a hold short, so returning to normal takes hold_frames after the last bad report
// (hysteresis against one lucky frame). The mean is updated after each test with every finite
// inlier fraction of a non-lost report, so a fall is judged against the level before it and a
// lasting new level becomes the mean within ~mean_reports.
//
// Duty limit: after max_hold_frames guarded frames in a row the guard stays silent
// (reason kBackoff) for backoff_frames frames, so a pipeline that stays degraded gets at most
// max_hold_frames / (max_hold_frames + backoff_frames) of the frames from the guard and the rest
// from the budget (KeepBudget does not charge guarded frames to the budget).
//
// "Not measured": NaN (and out-of-range values: inlier fraction outside [0, 1], negative residual)
// take no part in any rule; a pipeline that reports only NaN and lost = false, or reports nothing,
// makes the guard a no-op (advice {false, 1, kNone} on every frame).
//
// Latency: a report arrives after SLAM processed a kept frame, so the advice acts on the frames
// received after it; the holds count received frames (advise() calls).
//
// Pure logic: no I/O, no threads; report() and advise() neither allocate nor throw. One thread: a
// report from the SLAM thread must be handed to the thread that owns the guard and the gate.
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
