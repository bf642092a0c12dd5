// Profile switcher: picks, per kept frame, which Pareto profile the SLAM pipeline runs. Eligible
// profiles meet the targets (ate_m <= max_ate_m, time_per_frame_ms <= frame_budget_ms). With s the
// divergence statistic (divergence_statistic.hpp): s outside the active MS bound switches to the
// cheapest eligible profile whose bound covers s (none: the most robust one, "out of envelope");
// s well inside a cheaper profile's bound (shrunk by down_margin) for down_dwell_s switches down;
// never two switches within min_dwell_s (held_by_dwell). force() switches at once and freezes
// switching until release(); set_targets() re-evaluates eligibility at once. Every switch is a
// SwitchEvent with its reason, numbers and cost (per-pair costs, given as data).
// Pure logic: update() neither allocates nor throws. One thread: commands from another thread
// (DDS) must be handed to the thread that owns the switcher. Method: docs/policies.md, "Profile
// switcher".
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/policies/divergence_statistic.hpp"
#include "slamadapt/policies/types.hpp"

namespace slamadapt::policies {

/// What a switch between two profiles costs the pipeline (mirrors slam::ApplyMode).
enum class SwitchCost {
  kLive,      ///< free: takes effect at the next frame, map kept
  kResample,  ///< the map is resampled at the next frame
  kReinit,    ///< the pipeline re-initialises (new map at the current pose)
};
[[nodiscard]] const char* to_string(SwitchCost cost);  ///< "live", "resample", "reinit"

/// A profile's measured metrics (profile files: `metrics:`).
struct ProfileMetrics {
  double ate_m = 0.0;               ///< absolute trajectory error at the profile's MS bound, >= 0
  double time_per_frame_ms = 0.0;   ///< SLAM time per processed frame, > 0
  std::optional<double> memory_mb;  ///< >= 0
  std::optional<double> energy_j_per_frame;  ///< >= 0
  std::optional<double> rpe_m;               ///< >= 0
  /// Metrics with other names (kept so that profile files round-trip them).
  std::map<std::string, double> extra;
  bool operator==(const ProfileMetrics&) const = default;
};

/// One point of the front as the switcher sees it. It is the policy part of the one profile type,
/// profiles::Profile (which adds the pipeline parameters), so a profile file's profiles go to the
/// switcher as they are.
struct ProfilePoint {
  std::string name;
  MsBound ms_bound;
  ProfileMetrics metrics;
  bool operator==(const ProfilePoint&) const = default;
};

struct ApplicationTargets {
  double max_ate_m = std::numeric_limits<double>::infinity();        ///< > 0
  double frame_budget_ms = std::numeric_limits<double>::infinity();  ///< > 0
  void validate() const;  ///< throws std::invalid_argument, one line per broken rule
};

/// The eligibility rule: the profile's measured ATE and SLAM time meet the targets.
[[nodiscard]] inline bool meets_targets(const ProfileMetrics& m, const ApplicationTargets& t) {
  return m.ate_m <= t.max_ate_m && m.time_per_frame_ms <= t.frame_budget_ms;
}

/// Which metric makes a profile "cheaper".
enum class CostMetric {
  kTimePerFrame,    ///< time_per_frame_ms
  kEnergyPerFrame,  ///< energy_j_per_frame (profiles without it: time_per_frame_ms ordering after)
};
/// "time", "energy" (the names of `run --switch-cost` and a profile file's run.switch_cost).
[[nodiscard]] const char* to_string(CostMetric cost);
[[nodiscard]] std::optional<CostMetric> parse_cost_metric(std::string_view name);
inline constexpr const char* kCostMetricNames = "time or energy";

struct SwitcherOptions {
  /// The statistic s compared with the bounds (divergence_statistic.hpp, the definition the DSE
  /// measures bounds in). Default: the second largest of the last 5 kept frames (nearest-rank 0.75
  /// quantile of 5), so a single auto-exposure spike does not switch, two within five kept frames
  /// do (docs/policies.md, "Which divergence statistic drives it"). kRaw reacts to every frame.
  DivergenceStatistic statistic = DivergenceStatistic::kWindowQuantile;
  int window_frames = 5;   ///< 1..64
  double quantile = 0.75;  ///< in (0, 1]; nearest rank: the ceil(q * n)-th smallest of n values
  /// The three fields above as the shared definition's spec.
  [[nodiscard]] StatisticSpec statistic_spec() const {
    return StatisticSpec{statistic, window_frames, quantile};
  }

  /// "Well inside": s <= down_margin * M of the cheaper profile, in (0, 1].
  double down_margin = 0.5;
  /// How long s must stay well inside a cheaper profile's bound before switching down (s, >= 0).
  double down_dwell_s = 3.0;
  /// The same for a switch down that costs a re-initialisation (SwitchCost::kReinit: the map is
  /// lost), >= down_dwell_s. Switching up is never delayed by its cost: tracking needs it.
  double down_dwell_reinit_s = 10.0;
  /// Minimum time between two switches (anti-thrashing), seconds >= 0. Commands (force, release,
  /// target change) are not held by it, but they restart it.
  double min_dwell_s = 1.0;

  CostMetric cost = CostMetric::kTimePerFrame;

  void validate() const;  ///< throws std::invalid_argument, one line per broken rule
};

enum class SwitchReason {
  kBoundExceeded,     ///< s left the active bound; to the cheapest eligible profile covering s
  kCalm,              ///< s stayed well inside a cheaper profile's bound for down_dwell_s
  kOutOfEnvelope,     ///< no eligible profile covers s: to (or staying at) the most robust one
  kBackInEnvelope,    ///< an eligible profile covers s again (status; no switch by itself)
  kForced,            ///< force() command
  kReleased,          ///< release() command (a switch only when the active profile is ineligible)
  kTargetsChanged,    ///< set_targets() made the active profile ineligible
  kNoEligibleProfile, ///< no profile meets the targets: all are treated as eligible (status)
};
/// "bound_exceeded", "calm", "out_of_envelope", "back_in_envelope", "forced", "released",
/// "targets_changed", "no_eligible_profile".
[[nodiscard]] const char* to_string(SwitchReason reason);

/// A switch, or a change of status, with the numbers behind it.
struct SwitchEvent {
  double t_s = 0.0;
  SwitchReason reason = SwitchReason::kBoundExceeded;
  bool switched = false;     ///< false for status events (from == to)
  std::size_t from = 0;      ///< profile index before
  std::size_t to = 0;        ///< profile index after
  SwitchCost cost = SwitchCost::kLive;  ///< cost of from -> to (kLive when !switched)
  Divergence statistic;      ///< s at the time (NaN components when no frame was seen yet)
  MsBound from_bound;
  MsBound to_bound;
  double time_in_from_s = 0.0;  ///< how long `from` was active (since the last switch or the
                                ///< first update)
  double calm_s = 0.0;          ///< kCalm: how long s was well inside `to`'s shrunk bound
};

/// Result of one update().
struct SwitchDecision {
  std::size_t active = 0;       ///< profile to use from the next frame on
  bool switched = false;        ///< active changed in this update
  SwitchCost cost = SwitchCost::kLive;  ///< cost of the switch (kLive when !switched)
  Divergence statistic;         ///< s after this frame
  bool out_of_envelope = false; ///< no eligible profile covers s
  bool forced = false;          ///< a forced profile is in effect
  bool held_by_dwell = false;   ///< a switch was due but min_dwell_s had not passed
  int event_count = 0;          ///< events[0 .. event_count)
  std::array<SwitchEvent, 2> events{};
};

class ProfileSwitcher {
 public:
  /// `profiles` must not be empty; `initial` (default: the cheapest eligible profile) must index
  /// it. Throws std::invalid_argument on invalid options, targets or profiles (negative or
  /// non-finite bounds/metrics). All switch costs start as kLive.
  ProfileSwitcher(std::vector<ProfilePoint> profiles, ApplicationTargets targets,
                  SwitcherOptions options, std::optional<std::size_t> initial = std::nullopt);

  /// Feeds the divergence of one kept frame at time t_s (against the previous kept frame).
  /// NaN components are left out of the statistic. No allocation, no throw.
  [[nodiscard]] SwitchDecision update(double t_s, const Divergence& kept_frame_divergence);

  /// Costs of switching, row-major n x n: costs[from * n + to]. Throws std::invalid_argument on a
  /// wrong size.
  void set_switch_costs(std::vector<SwitchCost> costs);
  [[nodiscard]] SwitchCost switch_cost(std::size_t from, std::size_t to) const;

  /// Forces profile `index` (operator command): switches at once, ignoring eligibility and dwell;
  /// no automatic switch until release(). Returns the event (switched == false when it already was
  /// active). Throws std::out_of_range on a bad index (look names up with find()).
  SwitchEvent force(std::size_t index, double t_s);
  /// Ends a forced profile. When the active profile is not eligible, switches at once to the
  /// cheapest eligible profile that covers the current statistic (or the most robust one).
  std::optional<SwitchEvent> release(double t_s);
  /// New targets (e.g. a run-time ATE target); throws std::invalid_argument when invalid. When the
  /// active profile becomes ineligible (and nothing is forced), switches at once as release() does.
  /// Returns the switch event and/or a kNoEligibleProfile status event.
  std::vector<SwitchEvent> set_targets(const ApplicationTargets& targets, double t_s);

  [[nodiscard]] std::size_t active() const { return active_; }
  [[nodiscard]] const std::vector<ProfilePoint>& profiles() const { return profiles_; }
  [[nodiscard]] const ProfilePoint& profile(std::size_t index) const { return profiles_.at(index); }
  /// Index of the profile called `name`, if any.
  [[nodiscard]] std::optional<std::size_t> find(const std::string& name) const;
  [[nodiscard]] bool eligible(std::size_t index) const { return eligible_.at(index); }
  [[nodiscard]] const ApplicationTargets& targets() const { return targets_; }
  [[nodiscard]] const SwitcherOptions& options() const { return options_; }
  [[nodiscard]] bool forced() const { return forced_; }
  [[nodiscard]] bool out_of_envelope() const { return out_of_envelope_; }
  /// The statistic s after the last update (NaN components before the first).
  [[nodiscard]] Divergence statistic() const { return statistic_; }
  [[nodiscard]] long switch_count() const { return switch_count_; }

 private:
  [[nodiscard]] bool cheaper(std::size_t a, std::size_t b) const;
  [[nodiscard]] bool covers(std::size_t index, const Divergence& s, double margin) const;
  [[nodiscard]] std::optional<std::size_t> cheapest_covering(const Divergence& s) const;
  [[nodiscard]] std::size_t most_robust(const Divergence& s) const;
  [[nodiscard]] std::size_t best_for(const Divergence& s) const;
  void recompute_eligibility();
  SwitchEvent make_event(double t_s, SwitchReason reason, std::size_t to) const;
  void apply_switch(SwitchEvent& event, double t_s);
  /// update(): starts the clock on the first call; time running backwards restarts the dwells.
  void restart_clocks(double t_s);
  /// update(): enters or leaves the envelope (switching to the most robust); true when it switched.
  bool update_envelope(double t_s, bool now_out, bool dwell_ok, SwitchDecision& out);
  /// update(), s outside the active bound: to `covering` (none: most robust) unless dwell holds.
  void climb(double t_s,
             const std::optional<std::size_t>& covering,
             bool dwell_ok,
             SwitchDecision& out);
  /// update(), s inside the active bound: switches down to calm_target() unless dwell holds.
  void step_down(double t_s, bool dwell_ok, SwitchDecision& out);
  /// Updates calm_since_s_; the cheapest profile calm for its down dwell, if any.
  [[nodiscard]] std::optional<std::size_t> calm_target(double t_s);

  std::vector<ProfilePoint> profiles_;
  ApplicationTargets targets_;
  SwitcherOptions options_;
  std::vector<SwitchCost> costs_;
  std::vector<bool> eligible_;
  bool none_eligible_ = false;
  std::size_t active_ = 0;
  bool forced_ = false;
  bool out_of_envelope_ = false;
  bool has_switched_ = false;
  double last_switch_t_s_ = 0.0;
  bool has_time_ = false;
  double first_t_s_ = 0.0;
  long switch_count_ = 0;
  Divergence statistic_;
  std::vector<double> calm_since_s_;  ///< per profile; NaN: not calm
  DivergenceTracker tracker_;  ///< s, by the shared definition (divergence_statistic.hpp)
};

}  // namespace slamadapt::policies
