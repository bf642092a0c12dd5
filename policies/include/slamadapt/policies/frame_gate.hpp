// Frame gate: decides, per received frame, whether it is passed to SLAM. Kept: the first frame
// (also after reset() or a clock jump backwards), every frame while paused (the DDS pause
// command), delta_I >= tau_I or delta_D >= tau_D, or more than max_gap_s since the last kept frame:
//
//   pressure  p = clamp(law(b) + backlog_weight * q, 0, 1)       law(b) = (1 - b)^gamma by default
//   tau_X     = min(tau_min_X + (tau_max_X - tau_min_X) * p,  kappa * M_X)      X in {I, D}
//
// b: battery state of charge, q: SLAM queue fill fraction, M_X: the active profile's MS bound. So
// tau is non-increasing in b, non-decreasing in q, never above kappa * M_X (the cap wins over
// tau_min too). Other modes (GateMode): a keep budget on a motion measure, every frame, 1 in K.
// Pure logic: no I/O, no threads, no allocation in decide(). One gate per stream, one thread.
// Method and defaults: docs/policies.md, "Frame gate".
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "slamadapt/policies/keep_budget.hpp"
#include "slamadapt/policies/tracking_guard.hpp"
#include "slamadapt/policies/types.hpp"

namespace slamadapt::policies {

/// How the battery's state of charge b in [0, 1] maps to the gate's pressure in [0, 1]
/// (0 = thresholds at tau_min, 1 = at tau_max).
enum class ThresholdLaw {
  kPower,     ///< (1 - b)^gamma (default; gamma > 1: tau near tau_min until the battery is low)
  kLinear,    ///< 1 - b
  kConstant,  ///< 0: the battery is ignored (only the backlog raises tau)
  kCustom,    ///< GateOptions::custom_law(b), clamped to [0, 1]
};
/// "power", "linear", "constant", "custom"; parse takes the first three (a custom law is code).
[[nodiscard]] const char* to_string(ThresholdLaw law);
[[nodiscard]] std::optional<ThresholdLaw> parse_threshold_law(std::string_view name);
inline constexpr const char* kThresholdLawNames = "power, linear or constant";

/// Which rule keeps frames.
enum class GateMode {
  kDivergence,  ///< the rule at the top of this file (default)
  kEveryFrame,  ///< every frame is kept
  kFixedRate,   ///< frames P, P + K, P + 2K, ... are kept (K = keep_every, P = keep_phase)
  kBudget,      ///< GateInput::measure against KeepBudget's tau (keep_budget.hpp); no kappa cap
};

/// Stable lower-case name ("divergence", "every", "fixed", "budget").
[[nodiscard]] const char* to_string(GateMode mode);

struct GateOptions {
  GateMode mode = GateMode::kDivergence;
  /// kFixedRate: K, keep one frame in K of the stream (GateInput::sequence). >= 1.
  int keep_every = 1;
  /// kFixedRate: P in [0, K), the first kept frame (the throttle at each phase is a different
  /// choice of frames; comparisons report all of them).
  int keep_phase = 0;
  /// kBudget: the budget and its controller.
  KeepBudgetOptions budget;
  /// kBudget: SLAM's tracking quality steers the gate through a TrackingGuard (off:
  /// report_tracking is ignored). Off by default: measured, it pushed the kept count well over the
  /// budget (docs/results-gate.md).
  bool tracking_guard = false;
  TrackingGuardOptions guard;

  /// Threshold range for intensity divergence (nats), 0 <= tau_min <= tau_max. Defaults sized from
  /// the consecutive-frame KL of TUM fr1_rpy (docs/policies.md, "Threshold law").
  double tau_min_intensity = 0.02;
  double tau_max_intensity = 0.2;
  /// Threshold range for depth divergence (nats).
  double tau_min_depth = 0.02;
  double tau_max_depth = 0.2;

  ThresholdLaw law = ThresholdLaw::kPower;
  double gamma = 2.0;  ///< exponent of kPower, > 0
  /// Used when law == kCustom: b -> pressure. Called once per decide(); must not allocate or throw.
  std::function<double(double)> custom_law;

  /// Pressure added per unit of backlog (queue fill fraction in [0, 1]); 0 disables. With the
  /// default a full SLAM queue adds half of the threshold range.
  double backlog_weight = 0.5;

  /// Cap: tau_X <= kappa * M_X of the active profile, kappa in (0, 1].
  double kappa = 0.5;

  /// A frame is kept when more than this passed since the last kept frame (seconds, > 0).
  double max_gap_s = 0.5;

  /// Throws std::invalid_argument with one line per broken rule ("GateOptions.kappa = 1.5: must be
  /// in (0, 1]").
  void validate() const;
};

/// Why the gate kept or dropped a frame.
enum class GateReason {
  kFirstFrame,      ///< first frame, after reset(), or timestamp earlier than the last kept frame
  kPaused,          ///< gating paused: every frame kept
  kIntensity,       ///< delta_I >= tau_I
  kDepth,           ///< delta_D >= tau_D (and not delta_I >= tau_I)
  kGap,             ///< time since the last kept frame > max_gap_s (and neither divergence reached)
  kBelowThreshold,  ///< dropped: both divergences below their thresholds, gap within the limit
  kEveryFrame,      ///< GateMode::kEveryFrame: kept
  kFixedRateKeep,   ///< GateMode::kFixedRate: the one frame in K that is kept
  kFixedRate,       ///< GateMode::kFixedRate: dropped
  kMotion,          ///< GateMode::kBudget: the measure reached tau, or the max gap was reached
  kTrackingGuard,   ///< GateMode::kBudget: kept because tracking degraded
  kBudgetThrottle,  ///< GateMode::kBudget: no measure; kept by the throttle at the budget
};

/// Stable lower-case name ("first_frame", "paused", "intensity", "depth", "gap", "below_threshold",
/// "every_frame", "fixed_rate_keep", "fixed_rate", "motion", "tracking_guard", "budget_throttle").
[[nodiscard]] const char* to_string(GateReason reason);

/// What the gate is told about one frame.
struct GateInput {
  double t_s = 0.0;              ///< frame timestamp (source clock, seconds)
  std::uint64_t sequence = 0;    ///< position of the frame in the stream, 0-based (kFixedRate)
  Divergence divergence;         ///< against the last frame passed to SLAM
  /// kBudget: the motion measure against the last kept frame; NaN = not measured.
  double measure = std::numeric_limits<double>::quiet_NaN();
  double state_of_charge = 1.0;  ///< b; clamped to [0, 1], NaN treated as 0 (empty)
  double backlog = 0.0;          ///< SLAM queue fill fraction; clamped to [0, 1], NaN as 1 (full)
  /// MS bound of the active profile; the default (inf) means no cap.
  MsBound active_bound{std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity()};
};

struct GateDecision {
  bool keep = false;
  GateReason reason = GateReason::kBelowThreshold;
  Thresholds thresholds;          ///< tau used for this frame (after the cap); set in every mode
  Thresholds uncapped;            ///< tau from the law before the kappa cap
  bool capped_intensity = false;  ///< tau_I was lowered by the kappa cap
  bool capped_depth = false;      ///< tau_D was lowered by the kappa cap
  double pressure = 0.0;          ///< p in [0, 1] of the law (battery + backlog)
  double gap_s = 0.0;             ///< time since the last kept frame, seconds (0 for a first frame)
  /// kBudget: the tau the measure was compared with (NaN before it is known) and the keep
  /// fraction the budget held for this frame.
  double budget_tau = std::numeric_limits<double>::quiet_NaN();
  double budget_keep_fraction = std::numeric_limits<double>::quiet_NaN();
  /// kBudget: what was compared with budget_tau (BudgetDecision::level: the measure, or the path).
  double budget_level = std::numeric_limits<double>::quiet_NaN();
};

/// Thresholds for state of charge b, backlog q and active bound, by the law above. Pure function;
/// FrameGate::decide uses it. `options` must be valid.
[[nodiscard]] GateDecision compute_thresholds(const GateOptions& options, double state_of_charge,
                                              double backlog, const MsBound& active_bound);

class FrameGate {
 public:
  /// Throws std::invalid_argument with validate()'s message when `options` are invalid.
  explicit FrameGate(GateOptions options);

  /// Decides for one frame and, when kept, remembers its time as the last kept frame's.
  /// No allocation, no throw.
  [[nodiscard]] GateDecision decide(const GateInput& input);

  /// Pause (true: keep every frame, reason kPaused) or resume gating.
  void set_paused(bool paused) { paused_ = paused; }
  [[nodiscard]] bool paused() const { return paused_; }

  /// Forgets the last kept frame: the next frame is kept as kFirstFrame (e.g. after a re-init).
  void reset() {
    has_kept_ = false;
    budget_.reset();
  }

  /// kBudget: SLAM's tracking quality of a processed frame (NaN fields: not measured). No throw.
  void report_tracking(const TrackingQuality& quality) {
    if (options_.tracking_guard) guard_.report(quality);
  }
  /// kBudget: a new keep fraction in (0, 1] (e.g. a command); false (unchanged) when out of range.
  [[nodiscard]] bool set_keep_fraction(double fraction) { return budget_.set_keep_fraction(fraction); }

  [[nodiscard]] const GateOptions& options() const { return options_; }
  [[nodiscard]] const KeepBudget& budget() const { return budget_; }
  /// Time of the last kept frame; meaningless before the first decision.
  [[nodiscard]] double last_kept_t_s() const { return last_kept_t_s_; }

 private:
  void decide_budget(const GateInput& input, bool first, GateDecision& d);

  GateOptions options_;
  KeepBudget budget_;
  TrackingGuard guard_;
  bool paused_ = false;
  bool has_kept_ = false;
  double last_kept_t_s_ = 0.0;
};

}  // namespace slamadapt::policies
