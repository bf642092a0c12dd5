// Keep budget: moves the frame gate's threshold tau online so that the gate keeps a stated fraction
// of the frames (DESIGN.md "Frame gate": the threshold follows a budget, not only nats).
//
// Budget. The user states a keep fraction F in (0, 1] (or a SLAM rate R: F = min(1, R / stream
// rate), keep_fraction_for_rate()). The battery's state of charge b and the SLAM backlog q (queue
// fill fraction) scale it per frame:
//
//   s(b)  = battery_min_scale + (1 - battery_min_scale) * min(1, b / battery_knee)
//   F_eff = clamp(F * s(b) * (1 - backlog_weight * q),  min_budget_scale * F,  1)
//
// so above the knee the battery costs nothing, an empty battery multiplies the budget by
// battery_min_scale, a full SLAM queue takes backlog_weight of it, and the floor keeps at least
// min_budget_scale * F whatever happens.
//
// Controller. The gate's measure m (any units: nats, grey levels, metres) is taken against the last
// kept frame, so it grows with the gap and a frame is kept when m >= tau. Per charged frame
// (below), with k = 1 when kept and 0 when dropped:
//
//   ln tau  <-  clamp(ln tau + g_n * (k - F_eff),  ln tau_min,  ln min(tau_max, tau_cap))
//   g_n     =   max(gain, warmup_gain / n)            (n = charged frames since the start)
//
// A Robbins-Monro quantile tracker in ln tau: each keep raises tau by g(1 - F_eff), each drop
// lowers it by g F_eff, so tau settles where P(m >= tau) = F_eff whatever the distribution of m,
// and working in ln tau makes the step a relative one, the same for measures of any scale. Summing
// the updates (constant g, no clamp, no snap) gives the budget identity
//
//   kept - sum F_eff  =  (ln tau_end - ln tau_start) / g      over any run of charged frames,
//
// so the kept count never drifts from the budget by more than the range of ln tau over g: an
// integral controller with no steady-state error. The price of the fixed ratio of the two steps: a
// measure whose scale jumps by a factor r is absorbed in about ln r / (g (1 - F)) frames upwards
// (every frame kept meanwhile, so a burst of hard frames is kept) and ln r / (g F) downwards. The
// downward case is helped by the max-gap rule: when no frame reached tau within the max gap, tau
// drops at once to the largest measure seen over that gap (snap_on_max_gap), an upper bound of
// what the scene reaches now, from which the controller walks on.
//
// Measured with the defaults (tests/unit/policies/keep_budget_test.cpp, log-normal motion, measure
// i.i.d. or accumulated since the last kept frame, F in {1/2, 1/3, 1/4, 1/8}): kept fraction over
// frames 300-1300 within 0.003 of F; ln tau within a band of 0.3-0.8 in steady state; after a 10x
// change of scale tau is within 1.5x of its new level in 24-85 frames upwards and 15-250 downwards
// (250: accumulated measure, F = 1/8); a 30-frame burst of 10x motion is kept at 2-6x the budget.
//
// Rules, in order: the first frame (or the first after reset()) is kept; a frame the caller forces
// (force_keep, e.g. the tracking guard) is kept; a measured frame is kept when m >= tau_used, with
//
//   tau_used = min(tau, tau_cap) * tau_scale      (tau_cap: kappa * the active profile's MS bound)
//
// or when the gap reached the max gap, min(max_gap_frames, ceil(max_gap_periods / F_eff)) frames
// (the gate never waits forever); else it is dropped.
//
// Which frames are charged (the controller learns from them): measured frames decided by tau,
// including max-gap keeps, and (charge_forced, the default) forced frames and frames decided at a
// scaled tau, so that the kept fraction of all frames holds F_eff: a compute budget includes the
// frames the tracking guard asks for. With charge_forced = false those are outside the budget
// (tau does not rise right after a recovery, but the guard's keeps come on top of F). Never
// charged: first frames and unmeasured frames. So the long-run fraction of charged frames kept is
// F_eff.
//
// Bad input, never an exception on the frame path:
//   - measure NaN or negative: "not measured" (DESIGN's NaN rule: it triggers nothing). The frame
//     is decided by a throttle at the budget (kept once F_eff summed over the frames since the last
//     kept one reaches 1, reason kThrottle), so a stream without a measure degrades to the uniform
//     throttle at F_eff, not to one frame per max gap; tau does not move. +inf is measured (kept).
//   - measure 0 with tau not yet known: cannot set a scale; decided like an unmeasured frame.
//   - state of charge NaN or negative: unknown_state_of_charge (default 1: the budget as stated);
//     above 1: 1.
//   - backlog NaN: 1 (full: the side that protects SLAM); clamped to [0, 1].
//   - tau_cap NaN or negative: 0 (keep every measured frame; the gate's rule for a bad bound); a
//     cap below tau_min holds tau itself at tau_min. tau_scale NaN: 1, clamped to [0, 1].
//
// The path rule (rule = BudgetRule::kPath, spec suffix @path). The caller gives each frame's
// measure against the frame before it (a step of the motion travelled), not against the last kept
// frame. Each step is weighed against the typical step, w = min(m / mean_m, max_step_weight), with
// mean_m the running mean of the measured steps (the plain mean of the first path_window_frames,
// then an exponential one over that many frames); an unmeasured step weighs 1. The weights add up
// to a path P, and a frame is kept when
//
//   P >= lambda K_eff * tau_scale,   K_eff = 1 / F_eff     (then P <- min(P - lambda K_eff, K_eff))
//
// where lambda, in [1/4, 4], is a slow integral trim of the period: per charged frame
// ln lambda += path_trim_gain (k - F_eff), so that the kept fraction returns to F_eff whatever bias
// the weights have (a measure whose scale drifts, the cap on w); kept - sum F_eff =
// (ln lambda_end - ln lambda_start) / path_trim_gain while lambda is inside its clamp. Known
// imperfection: lambda swings within each period (it falls by g (1 - F) between two keeps and is
// below 1 at each keep), so on constant steps a carry of about g (1 - F) K builds up and one gap
// in 1 / (g (1 - F) K) periods is K - 1 instead of K (1 of 200 gaps at K = 2, 4 of 50 at K = 8;
// tested). Updating lambda once per keep by g (1 - sum of F_eff over the gap) would remove the
// swing with the same identity; not done, because the evaluation in docs/results-gate.md was
// measured with this rule.
// so on a steady stream every K-th frame is kept (the throttle is the case w = 1), and otherwise the
// frames go where the steps are large: a stretch twice as fast gets twice the frames, and a calm
// one gives its share to the next fast one, within the mean's window. The carry (P - K_eff, at
// most one period) keeps the budget identity: kept = floor(sum of w / K_eff) when F is constant.
// Forced frames are charged the same way (P <- max(P - K_eff, -K_eff)); the max gap keeps and
// resets P to 0. tau in BudgetDecision is lambda K_eff * tau_scale and `level` is P (path units: typical
// steps); tau_cap does not apply (an MS bound is a divergence against the last kept frame, not a
// path). Measured against the threshold rule in docs/results-gate.md.
//
// Pure logic: no I/O, no threads; decide() neither allocates nor throws. One instance per stream,
// used by one thread.
#pragma once

#include <cstdint>
#include <limits>

namespace slamadapt::policies {

/// How the measure decides (see the top of this file).
enum class BudgetRule {
  kThreshold,  ///< m (against the last kept frame) >= tau, tau moved by the quantile controller
  kPath,       ///< the weighed steps (each frame against the one before it) add up to 1 / F
};

struct KeepBudgetOptions {
  /// F: the fraction of frames to keep, in (0, 1]. 1/2 keeps every other frame on a steady stream.
  double keep_fraction = 0.5;
  BudgetRule rule = BudgetRule::kThreshold;
  /// kPath: frames over which the typical step is averaged (>= 1); 300 = 10 s at 30 Hz, so that
  /// the frames follow the motion over seconds, not only its latest change.
  int path_window_frames = 300;
  /// kPath: the largest weight one step can have (> 0), so that a single spike (an exposure step)
  /// cannot spend several periods of budget at once; the mean learns from the capped steps too.
  double max_step_weight = 4.0;
  /// kPath: gain g of the period's slow trim ln lambda (in [0, 1]; 0: off), see the top of the file.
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

  /// g: step of ln tau per charged frame, in (0, 1]. Larger adapts faster and keeps bursts for
  /// less time, with a wider band of tau; 0.1 absorbs a 10x change of the measure's scale in
  /// 15-250 frames depending on F and direction, and keeps ln tau in a band of 0.3-0.8 on a
  /// stationary stream (measured, see above).
  double gain = 0.1;
  /// c of the start-up gain c / n (Robbins-Monro), >= 0; 0 disables. With 2 the first few hundred
  /// frames already hold the budget though tau started from the first measure.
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
  /// On a max-gap keep, tau drops to the largest measure seen over the gap (see above).
  bool snap_on_max_gap = true;
  /// Forced frames and frames decided at a scaled tau count against the budget (true, default):
  /// the kept fraction then holds F whatever the tracking guard does, which is what a compute
  /// budget means (measured: with false, the guard's keeps on real fr1_rpy pushed a 1/3 budget to
  /// ~0.4 of the frames; docs/results-gate.md). false: they are outside the budget (not charged).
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
  /// m: the gate's measure of this frame against the last kept frame (measure units, >= 0);
  /// NaN or negative: not measured.
  double measure = std::numeric_limits<double>::quiet_NaN();
  /// b in [0, 1]; NaN or negative: KeepBudgetOptions::unknown_state_of_charge.
  double state_of_charge = std::numeric_limits<double>::quiet_NaN();
  /// q: SLAM queue fill fraction in [0, 1]; NaN: 1.
  double backlog = 0.0;
  /// Upper bound of tau for this frame (measure units), e.g. kappa * M of the active profile;
  /// +inf: none. tau itself is clamped to it too, so a long cap does not wind the controller up.
  double tau_cap = std::numeric_limits<double>::infinity();
  /// Keep this frame whatever m (not charged). From the tracking guard (GuardAdvice::force_keep) or
  /// the caller's own rules (pause).
  bool force_keep = false;
  /// Multiplies tau for this frame, in [0, 1] (GuardAdvice::tau_scale); not charged unless 1.
  double tau_scale = 1.0;
};

struct BudgetDecision {
  bool keep = false;
  BudgetReason reason = BudgetReason::kBelowThreshold;
  /// tau_used: what m was compared with (measure units); NaN while tau is not known yet.
  double tau = std::numeric_limits<double>::quiet_NaN();
  double keep_fraction = 0.0;  ///< F_eff of this frame
  /// Frames since the last kept frame, this one included (1: the previous frame was kept); 0 for a
  /// first frame.
  std::int64_t gap_frames = 0;
  std::int64_t max_gap_frames = 0;  ///< the max gap in force for this frame
  bool charged = false;             ///< the controller learned from this frame
  /// What was compared with tau: the measure (kThreshold) or the path P after this frame's step
  /// (kPath); NaN when nothing was compared.
  double level = std::numeric_limits<double>::quiet_NaN();
};

class KeepBudget {
 public:
  /// Throws std::invalid_argument (KeepBudgetOptions::validate) when `options` are invalid.
  explicit KeepBudget(const KeepBudgetOptions& options);

  /// Decides for one received frame and updates tau. No allocation, no throw.
  [[nodiscard]] BudgetDecision decide(const BudgetInput& input) noexcept;

  /// F_eff for a state of charge and a backlog, by the rule above (bad values as documented).
  [[nodiscard]] double effective_keep_fraction(double state_of_charge,
                                               double backlog) const noexcept;

  /// Changes F (e.g. a command); false and nothing changed unless in (0, 1].
  [[nodiscard]] bool set_keep_fraction(double keep_fraction) noexcept;

  /// Forgets the last kept frame (the next frame is kFirstFrame, e.g. after a SLAM re-init); tau,
  /// the measure's scale, is kept.
  void reset() noexcept;
  /// Back to the state after construction: tau unknown again, warm-up gain again.
  void restart() noexcept;

  /// Current tau of the controller (before cap and scale); NaN while not known. kPath: NaN.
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
};

}  // namespace slamadapt::policies
