// Keep budget: moves the frame gate's threshold tau online so that the gate keeps a stated
// fraction F in (0, 1] of the frames, scaled per frame by the battery's state of charge b and the
// SLAM backlog q (queue fill fraction, [0, 1]) to
//   F_eff = clamp(F * s(b) * (1 - backlog_weight * q),  min_budget_scale * F,  1),
//   s(b)  = battery_min_scale + (1 - battery_min_scale) * min(1, b / battery_knee).
// The measure m and tau are in the caller's units (nats, grey levels, pixels: any scale). Kept
// always: the first frame (and the first after reset()), forced frames, and a frame whose gap
// reached the max gap; otherwise BudgetRule decides. Over the charged frames the kept fraction
// holds F_eff. Bad input is a value, never an exception (see each BudgetInput field).
// Pure logic: no I/O, no threads; decide() neither allocates nor throws. One instance per stream,
// used by one thread. Method, derivation and measured figures: docs/policies.md, "Budget mode: a
// keep fraction held on a motion measure".
#pragma once

#include <cstdint>
#include <limits>

namespace slamadapt::policies {

/// How the measure decides; tau_used = min(tau, tau_cap) * tau_scale, k = 1 kept / 0 dropped.
/// kThreshold: kept when m >= tau_used; per charged frame
///   ln tau <- clamp(ln tau + g_n (k - F_eff),  ln tau_min,  ln min(tau_max, tau_cap)),
///   g_n = max(gain, warmup_gain / n), n = charged frames since the start,
/// so kept - sum F_eff = (ln tau_end - ln tau_start) / g over charged frames (constant g, no clamp,
/// no snap): no drift from the budget.
/// kPath: each step weighs w = min(m / mean step, max_step_weight) (unmeasured: 1); the weights add
/// up to a path P; kept when P >= lambda * tau_scale / F_eff, then P <- min(P - lambda / F_eff,
/// 1 / F_eff). Forced keeps: P <- max(P - 1 / F_eff, -1 / F_eff); the max gap resets P to 0. lambda
/// in [1/4, 4]: ln lambda += path_trim_gain (k - F_eff) per charged frame. tau_cap does not apply.
/// On constant steps one gap in 1 / (path_trim_gain (1 - F) K) periods is K - 1 instead of K,
/// K = 1 / F (lambda swings within a period; kept as measured in docs/results-gate.md).
enum class BudgetRule {
  kThreshold,  ///< m (against the last kept frame) >= tau, tau moved by the quantile controller
  kPath,       ///< the weighed steps (each frame against the one before it) add up to 1 / F
};

struct KeepBudgetOptions {
  /// F: the fraction of frames to keep, in (0, 1]. 1/2 keeps every other frame on a steady stream.
  double keep_fraction = 0.5;
  BudgetRule rule = BudgetRule::kThreshold;
  /// kPath: frames over which the typical step is averaged (>= 1): the plain mean of the first
  /// this many, then an exponential one over as many. 300 = 10 s at 30 Hz.
  int path_window_frames = 300;
  /// kPath: the largest weight one step can have (> 0), so that a single spike (an exposure step)
  /// cannot spend several periods of budget at once; the mean learns from the capped steps too.
  double max_step_weight = 4.0;
  /// kPath: gain of the period's slow trim ln lambda, in [0, 1]; 0: off (BudgetRule::kPath).
  double path_trim_gain = 0.02;

  /// b at or above which the battery does not scale the budget, in (0, 1].
  double battery_knee = 0.3;
  /// s(0): the budget's scale at an empty battery, in (0, 1].
  double battery_min_scale = 0.5;
  /// b used when the reported state of charge is NaN or negative, in [0, 1]. The default 1 reads
  /// "no battery reading" as "no battery to save" (a bench supply, a desktop).
  double unknown_state_of_charge = 1.0;
  /// Part of the budget a full SLAM queue takes away, in [0, 1]; 0 ignores the backlog.
  double backlog_weight = 0.5;
  /// Floor: F_eff >= min_budget_scale * F, in (0, 1].
  double min_budget_scale = 0.25;

  /// g: step of ln tau per charged frame, in (0, 1]. Larger adapts faster, with a wider band of
  /// tau (figures for the default: docs/policies.md).
  double gain = 0.1;
  /// c of the start-up gain c / n (Robbins-Monro), >= 0; 0 disables. It lets the first frames hold
  /// the budget while tau is still far from its level.
  double warmup_gain = 2.0;
  /// Start value of tau (measure units, in [tau_min, tau_max]); NaN (default): the first positive
  /// finite measure after the first frame divided by F (the measure of a 1/F-frame gap if it grows
  /// linearly with the gap; clamped to [tau_min, tau_max]), so that no scale has to be known.
  double tau_initial = std::numeric_limits<double>::quiet_NaN();
  /// Clamp of tau (measure units), 0 < tau_min < tau_max (tau_max may be +inf). The defaults only
  /// stop a runaway (a static camera driving tau toward 0); set them to the measure's plausible
  /// range when it is known.
  double tau_min = 1e-6;
  double tau_max = 1e6;
  /// On a max-gap keep, tau drops to the largest measure seen over the gap (kThreshold).
  bool snap_on_max_gap = true;
  /// Charged frames (the controller learns from them): measured frames decided by tau, max-gap
  /// keeps included, and, when true (default), forced frames and frames decided at a scaled tau,
  /// so that the kept fraction of all frames holds F_eff, guard's keeps included. false: those are
  /// outside the budget and come on top of F (docs/results-gate.md). First and unmeasured frames
  /// are never charged.
  bool charge_forced = true;

  /// The max gap in frames: min(max_gap_frames, ceil(max_gap_periods / F_eff)). max_gap_frames >= 1
  /// bounds the wait whatever F_eff (90 = 3 s at 30 Hz); max_gap_periods >= 1, in budget periods,
  /// keeps the rule from undercutting the budget.
  int max_gap_frames = 90;
  double max_gap_periods = 4.0;

  /// Throws std::invalid_argument naming every broken field.
  void validate() const;
};

/// F for a SLAM frame rate: min(1, slam_rate_hz / stream_rate_hz). Throws std::invalid_argument
/// unless both are finite and > 0.
[[nodiscard]] double keep_fraction_for_rate(double slam_rate_hz, double stream_rate_hz);

/// Why the budget kept or dropped a frame.
enum class BudgetReason {
  kFirstFrame,      ///< kept: first frame, or first after reset()
  kForced,          ///< kept: the caller forced it (BudgetInput::force_keep)
  kThreshold,       ///< kept: m >= tau_used
  kMaxGap,          ///< kept: the gap reached the max gap, m < tau_used
  kThrottle,        ///< kept: unmeasured frame, the throttle at F_eff came round
  kBelowThreshold,  ///< dropped: m < tau_used within the max gap
  kUnmeasured,      ///< dropped: unmeasured frame, waiting for the throttle
};

/// Stable lower-case name ("first_frame", "forced", "threshold", "max_gap", "throttle",
/// "below_threshold", "unmeasured").
[[nodiscard]] const char* to_string(BudgetReason reason);

/// What the budget is told about one received frame.
struct BudgetInput {
  /// m: the gate's measure of this frame (measure units, >= 0; +inf counts as measured), against
  /// the last kept frame (kThreshold) or the frame before (kPath). NaN or negative: not measured,
  /// the frame is decided by a throttle at F_eff (kept once F_eff summed since the last kept frame
  /// reaches 1: kThrottle) and tau does not move. 0 while tau is not known: decided as unmeasured.
  double measure = std::numeric_limits<double>::quiet_NaN();
  /// b in [0, 1]; NaN or negative: KeepBudgetOptions::unknown_state_of_charge; above 1: 1.
  double state_of_charge = std::numeric_limits<double>::quiet_NaN();
  /// q: SLAM queue fill fraction, clamped to [0, 1]; NaN: 1 (full: the side that protects SLAM).
  double backlog = 0.0;
  /// Upper bound of tau for this frame (measure units), e.g. kappa * M of the active profile;
  /// +inf: none; NaN or negative: 0 (keep every measured frame). tau itself is clamped to it too
  /// (a cap below tau_min holds tau at tau_min). kThreshold only.
  double tau_cap = std::numeric_limits<double>::infinity();
  /// Keep this frame whatever m (charged when KeepBudgetOptions::charge_forced). From the tracking
  /// guard (GuardAdvice::force_keep) or the caller's own rules (pause).
  bool force_keep = false;
  /// Multiplies tau for this frame, clamped to [0, 1], NaN: 1 (GuardAdvice::tau_scale). Below 1
  /// the frame is charged only when KeepBudgetOptions::charge_forced.
  double tau_scale = 1.0;
};

struct BudgetDecision {
  bool keep = false;
  BudgetReason reason = BudgetReason::kBelowThreshold;
  /// tau_used: what `level` was compared with (measure units; kPath: lambda * tau_scale / F_eff,
  /// in typical steps); NaN while tau is not known yet.
  double tau = std::numeric_limits<double>::quiet_NaN();
  double keep_fraction = 0.0;  ///< F_eff of this frame
  /// Frames since the last kept frame, this one included (1: the previous frame was kept); 0 for a
  /// first frame.
  std::int64_t gap_frames = 0;
  std::int64_t max_gap_frames = 0;  ///< the max gap in force for this frame
  bool charged = false;             ///< the controller learned from this frame
  /// What was compared with tau: the measure (kThreshold) or the path P after this frame's step
  /// (kPath, in typical steps); NaN when nothing was compared.
  double level = std::numeric_limits<double>::quiet_NaN();
};

class KeepBudget {
 public:
  /// Throws std::invalid_argument (KeepBudgetOptions::validate) when `options` are invalid.
  explicit KeepBudget(const KeepBudgetOptions& options);

  /// Decides for one received frame and updates tau. No allocation, no throw.
  [[nodiscard]] BudgetDecision decide(const BudgetInput& input) noexcept;

  /// F_eff for a state of charge and a backlog (formula at the top; bad values as in BudgetInput).
  [[nodiscard]] double effective_keep_fraction(double state_of_charge,
                                               double backlog) const noexcept;

  /// Changes F (e.g. a command); false and nothing changed unless in (0, 1].
  [[nodiscard]] bool set_keep_fraction(double keep_fraction) noexcept;

  /// Forgets the last kept frame (the next frame is kFirstFrame, e.g. after a SLAM re-init); tau,
  /// the measure's scale, is kept.
  void reset() noexcept;
  /// Back to the state after construction: tau unknown again, warm-up gain again.
  void restart() noexcept;

  /// Current tau of the controller (before cap and scale, measure units); NaN while not known and
  /// under kPath.
  [[nodiscard]] double tau() const noexcept;
  [[nodiscard]] double keep_fraction() const noexcept { return options_.keep_fraction; }
  [[nodiscard]] const KeepBudgetOptions& options() const noexcept { return options_; }

  /// Counters since construction or restart().
  [[nodiscard]] std::int64_t frames() const noexcept { return frames_; }
  [[nodiscard]] std::int64_t kept() const noexcept { return kept_; }
  [[nodiscard]] std::int64_t charged() const noexcept { return charged_; }
  [[nodiscard]] std::int64_t charged_kept() const noexcept { return charged_kept_; }

 private:
  KeepBudgetOptions options_;
  bool has_kept_ = false;
  bool tau_known_ = false;
  double log_tau_ = 0.0;
  std::int64_t gap_frames_ = 0;   ///< frames since the last kept frame (received, dropped)
  double gap_max_measure_ = 0.0;  ///< largest measure since the last kept frame
  bool throttle_valid_ = false;   ///< throttle_credit_ follows a run of unmeasured frames
  double throttle_credit_ = 0.0;
  std::int64_t frames_ = 0;
  std::int64_t kept_ = 0;
  std::int64_t charged_ = 0;
  std::int64_t charged_kept_ = 0;
  // kPath
  double path_ = 0.0;             ///< P: weighed steps since the last keep, with the carry
  double mean_step_ = 0.0;        ///< running mean of the measured steps
  std::int64_t steps_ = 0;        ///< measured steps so far (for the plain mean at the start)

  BudgetDecision decide_path(const BudgetInput& input, BudgetDecision d) noexcept;
  /// kThreshold: keep and reason of a frame once d.tau is set (first, forced, m vs tau, throttle).
  void classify_threshold(const BudgetInput& input,
                          bool usable,
                          double scale,
                          BudgetDecision& d) noexcept;
  /// kThreshold, unmeasured frame: the throttle at F_eff decides.
  void throttle(BudgetDecision& d) noexcept;
  /// kThreshold, charged frame: moves ln tau (gain, max-gap snap, clamp below the cap).
  void charge_threshold(const BudgetDecision& d, double cap) noexcept;
  /// kThreshold: counters and the gap after the decision.
  void commit_threshold(const BudgetDecision& d) noexcept;
};

}  // namespace slamadapt::policies
