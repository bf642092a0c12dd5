// What the runtime says about itself: its state, its adaptation events, one decision per frame, one
// pose per processed frame, and the commands it accepts. Plain C++ value types, so that observers
// (the DDS bridge, the output writers, a user's code) can copy them without pulling in the runtime.
// Allocation: FrameDecision, FramePose and RuntimeState (on or next to the frame path) hold no heap
// memory (names are `Name`, truncated to kNameCapacity - 1 bytes), so copying them never
// allocates; AdaptationEvent and Command (a few per run) use std::string.
// Times: `t_s` is the frame's timestamp on the source's clock (seconds); `wall_ns` is
// std::chrono::system_clock, nanoseconds since the Unix epoch; latencies are steady_clock,
// milliseconds. Divergences are in their measure's units (nats for the KL measures, the default);
// NaN (kNotComputed) means "not computed", e.g. a frame dropped before the gate saw it.
// Threads and queues: docs/runtime.md, "How the runtime works".
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

namespace slamadapt::runtime {

/// A string of at most N - 1 bytes stored inline (no heap). Assigning a longer string truncates it
/// (the profile file validator limits names well below this, so truncation is a last resort).
template <std::size_t N>
class FixedString {
  static_assert(N >= 2 && N <= 256, "FixedString capacity must fit its one-byte length");

 public:
  FixedString() = default;
  explicit FixedString(std::string_view s) { assign(s); }

  void assign(std::string_view s) {
    size_ = static_cast<std::uint8_t>(std::min(s.size(), N - 1));
    std::memcpy(chars_.data(), s.data(), size_);
    chars_[size_] = '\0';
  }
  FixedString& operator=(std::string_view s) {
    assign(s);
    return *this;
  }
  [[nodiscard]] std::string_view view() const { return {chars_.data(), size_}; }
  [[nodiscard]] const char* c_str() const { return chars_.data(); }
  [[nodiscard]] std::string str() const { return std::string(view()); }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  static constexpr std::size_t capacity() { return N - 1; }

  friend bool operator==(const FixedString& a, const FixedString& b) { return a.view() == b.view(); }
  friend bool operator==(const FixedString& a, std::string_view b) { return a.view() == b; }

 private:
  std::array<char, N> chars_{};
  std::uint8_t size_ = 0;
};

inline constexpr std::size_t kNameCapacity = 64;
/// A profile (or pipeline) name held without heap memory: at most 63 bytes.
using Name = FixedString<kNameCapacity>;

inline constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Per-frame decision

/// Why a frame was kept or dropped. One reason per frame: the first rule that applied, in the
/// order listed for kept frames (first frame, forced, gap, intensity, depth).
enum class DecisionReason : std::uint8_t {
  // kept (passed to SLAM)
  kFirstFrame,         ///< first frame of the run (or after a pipeline restart): no reference yet
  kGatingPaused,       ///< gating is paused by command: every frame is kept
  kMaxGap,             ///< the time since the last kept frame exceeded the gate's max_gap_s
  kIntensityDivergence,  ///< delta_I >= tau_I
  kDepthDivergence,      ///< delta_D >= tau_D (and delta_I < tau_I)
  kEveryFrame,         ///< comparison mode GateMode::kEveryFrame: every frame is kept
  kFixedRateKeep,      ///< comparison mode GateMode::kFixedRate: the one frame in k that is kept
  // dropped
  kBelowThreshold,     ///< delta_I < tau_I and delta_D < tau_D: too little new information
  kInputQueueFull,     ///< the source side overran the gate; the oldest queued frame was dropped
  kSlamQueueFull,      ///< kept by the gate, but the SLAM queue was full; dropped (oldest policy)
  kInvalidFrame,       ///< divergence could not be computed (empty image, size change, no data)
  kFixedRate,          ///< dropped by the fixed-rate throttle (comparison mode, keep 1 in k)
  kRuntimeStopped,     ///< kept, but the run stopped (SLAM fault, kStop) before SLAM took it
  // kept (budget mode, GateMode::kBudget; appended so that published numbers stay)
  kMotion,             ///< the gate's motion measure reached the budget's tau
  kTrackingGuard,      ///< SLAM's tracking degraded: the tracking guard keeps the next frames
  kBudgetThrottle,     ///< no measure for this frame: kept by the throttle at the budget
  // dropped (appended)
  kBadStamp,           ///< the stamp is not finite, implausible (> 1e10 s) or not increasing
};

/// True for the reasons that pass a frame to SLAM.
[[nodiscard]] constexpr bool is_kept(DecisionReason r) {
  return r == DecisionReason::kFirstFrame || r == DecisionReason::kGatingPaused ||
         r == DecisionReason::kMaxGap || r == DecisionReason::kIntensityDivergence ||
         r == DecisionReason::kDepthDivergence || r == DecisionReason::kEveryFrame ||
         r == DecisionReason::kFixedRateKeep || r == DecisionReason::kMotion ||
         r == DecisionReason::kTrackingGuard || r == DecisionReason::kBudgetThrottle;
}

/// Stable lower-case names (used in CSV, JSON and DDS strings; never change a published one).
[[nodiscard]] constexpr std::string_view to_string(DecisionReason r) {
  switch (r) {
    case DecisionReason::kFirstFrame: return "first_frame";
    case DecisionReason::kGatingPaused: return "gating_paused";
    case DecisionReason::kMaxGap: return "max_gap";
    case DecisionReason::kIntensityDivergence: return "intensity_divergence";
    case DecisionReason::kDepthDivergence: return "depth_divergence";
    case DecisionReason::kEveryFrame: return "every_frame";
    case DecisionReason::kFixedRateKeep: return "fixed_rate_keep";
    case DecisionReason::kBelowThreshold: return "below_threshold";
    case DecisionReason::kInputQueueFull: return "input_queue_full";
    case DecisionReason::kSlamQueueFull: return "slam_queue_full";
    case DecisionReason::kInvalidFrame: return "invalid_frame";
    case DecisionReason::kFixedRate: return "fixed_rate";
    case DecisionReason::kRuntimeStopped: return "runtime_stopped";
    case DecisionReason::kMotion: return "motion";
    case DecisionReason::kTrackingGuard: return "tracking_guard";
    case DecisionReason::kBudgetThrottle: return "budget_throttle";
    case DecisionReason::kBadStamp: return "bad_stamp";
  }
  return "unknown";
}

/// One per frame that reached the runtime, emitted when its fate is known: by the gate thread for
/// frames the gate saw, or by the gate thread on behalf of the source side for frames dropped from
/// the full input queue (then delta_* and tau_* are NaN). A frame kept by the gate and later
/// dropped because the SLAM queue was full gets a second decision with reason kSlamQueueFull.
struct FrameDecision {
  double t_s = 0.0;             ///< frame timestamp, source clock
  std::int64_t index = -1;      ///< the frame's index in the stream
  std::uint64_t sequence = 0;   ///< 0-based count of frames pushed into the runtime
  double delta_I = kNotComputed;  ///< intensity divergence against the reference (last kept) frame
  double delta_D = kNotComputed;  ///< depth divergence against the reference frame
  /// Divergence against the previous frame the gate saw (kept or not), for logs and difficulty
  /// statistics; the gate does not use it.
  double delta_I_consecutive = kNotComputed;
  double delta_D_consecutive = kNotComputed;
  double tau_I = kNotComputed;    ///< intensity threshold in effect for this frame
  double tau_D = kNotComputed;    ///< depth threshold in effect for this frame
  /// Budget mode (GateMode::kBudget): the gate's motion measure against the reference, the tau it
  /// was compared with, and the keep fraction the budget held (NaN in other modes).
  double gate_measure = kNotComputed;
  double gate_tau = kNotComputed;
  double keep_fraction = kNotComputed;
  double battery_soc = kNotComputed;  ///< state of charge in [0, 1] the gate used
  /// The profile switcher's statistic s (policies::ProfileSwitcher::statistic(), updated on kept
  /// frames; NaN before the first update or with switching off) and the MS bound of the profile
  /// active when the gate decided: the two numbers a switch compares (timeline plot).
  double switch_stat_I = kNotComputed;
  double switch_stat_D = kNotComputed;
  double bound_I = kNotComputed;
  double bound_D = kNotComputed;
  bool kept = false;            ///< passed to the SLAM queue
  DecisionReason reason = DecisionReason::kBelowThreshold;
  Name active_profile;          ///< the profile active when the gate decided
  double decision_latency_ms = kNotComputed;  ///< arrival (push) to decision, steady clock
  double gate_work_ms = kNotComputed;  ///< the gate's own work: divergence + decision (no waiting)
  std::int64_t wall_ns = 0;
};

/// How the SLAM pipeline tracked a processed frame.
enum class PoseStatus : std::uint8_t { kOk, kDegraded, kLost, kFailed };

[[nodiscard]] constexpr std::string_view to_string(PoseStatus s) {
  switch (s) {
    case PoseStatus::kOk: return "ok";
    case PoseStatus::kDegraded: return "degraded";
    case PoseStatus::kLost: return "lost";
    case PoseStatus::kFailed: return "failed";
  }
  return "unknown";
}

/// One per frame the SLAM thread processed (or tried to: kFailed when the stage threw or stalled).
struct FramePose {
  double t_s = 0.0;
  std::int64_t index = -1;
  std::uint64_t sequence = 0;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  PoseStatus status = PoseStatus::kOk;
  Name profile;                 ///< the profile the frame was processed with
  double slam_ms = kNotComputed;  ///< wall time of Pipeline::process for this frame
  /// CPU time of the SLAM thread during that call (the whole cost when the pipeline runs on one
  /// thread, e.g. kinfu with threads=1; its own worker threads are not counted).
  double slam_cpu_ms = kNotComputed;
  double pose_latency_ms = kNotComputed;  ///< arrival (push) to pose available, steady clock
  double energy_j = 0.0;        ///< energy charged to the battery model for this frame
  /// The pipeline's tracking quality (slam::TrackingQuality; NaN: not measured).
  double inlier_fraction = kNotComputed;
  double residual_m = kNotComputed;
  bool has_ground_truth = false;  ///< the frame carried a ground-truth pose
  Eigen::Isometry3d T_world_cam_gt = Eigen::Isometry3d::Identity();
  std::int64_t wall_ns = 0;
};

// ---------------------------------------------------------------------------------------------
// Commands

enum class CommandKind : std::uint8_t {
  kForceProfile,    ///< use `profile` until released (the switcher stops switching)
  kReleaseProfile,  ///< give control back to the switcher
  kSetAteTarget,    ///< change the application's ATE target (eligibility of profiles), metres
  kPauseGating,     ///< keep every frame (thresholds ignored) until resumed
  kResumeGating,    ///< gate again
};

[[nodiscard]] constexpr std::string_view to_string(CommandKind k) {
  switch (k) {
    case CommandKind::kForceProfile: return "force_profile";
    case CommandKind::kReleaseProfile: return "release_profile";
    case CommandKind::kSetAteTarget: return "set_ate_target";
    case CommandKind::kPauseGating: return "pause_gating";
    case CommandKind::kResumeGating: return "resume_gating";
  }
  return "unknown";
}

/// Parses the names of to_string(CommandKind); false when `s` is none of them.
[[nodiscard]] constexpr bool parse_command_kind(std::string_view s, CommandKind& out) {
  for (const CommandKind k :
       {CommandKind::kForceProfile, CommandKind::kReleaseProfile, CommandKind::kSetAteTarget,
        CommandKind::kPauseGating, CommandKind::kResumeGating}) {
    if (to_string(k) == s) {
      out = k;
      return true;
    }
  }
  return false;
}

/// A request from outside (DDS, the embedding application) to steer the runtime.
struct Command {
  CommandKind kind = CommandKind::kReleaseProfile;
  std::string profile;          ///< kForceProfile: the profile's name as in the profile file
  double ate_target_m = kNotComputed;  ///< kSetAteTarget: > 0 and finite; +inf means "no target"
  std::string origin;           ///< who sent it, for the event log (e.g. "dds", "api")
  std::uint64_t id = 0;         ///< the sender's correlation id, echoed in the answering event
};

/// The answer to a command: accepted, or rejected with the rule it broke.
struct CommandResult {
  bool accepted = false;
  std::string reason;  ///< empty when accepted; otherwise one line naming the field and the rule
  [[nodiscard]] explicit operator bool() const { return accepted; }
};

/// Checks a command against what the runtime knows: the names of the loaded profiles. It does not
/// check whether the runtime accepts commands at all (that is RuntimeOptions::accept_commands).
[[nodiscard]] inline CommandResult validate(const Command& c,
                                            std::span<const std::string> profile_names) {
  switch (c.kind) {
    case CommandKind::kForceProfile: {
      if (c.profile.empty()) return {false, "force_profile: field 'profile' is empty"};
      if (std::find(profile_names.begin(), profile_names.end(), c.profile) ==
          profile_names.end()) {
        std::string known;
        for (const auto& n : profile_names) known += (known.empty() ? "" : ", ") + n;
        return {false, "force_profile: no profile named '" + c.profile + "' (loaded: " + known +
                           ")"};
      }
      return {true, {}};
    }
    case CommandKind::kSetAteTarget:
      if (std::isnan(c.ate_target_m) || c.ate_target_m <= 0.0) {
        return {false, "set_ate_target: field 'ate_target_m' must be > 0 (metres) or +inf, got " +
                           std::to_string(c.ate_target_m)};
      }
      return {true, {}};
    case CommandKind::kReleaseProfile:
    case CommandKind::kPauseGating:
    case CommandKind::kResumeGating:
      return {true, {}};
  }
  return {false, "unknown command kind"};
}

// ---------------------------------------------------------------------------------------------
// Adaptation events

enum class EventKind : std::uint8_t {
  kStarted,           ///< the runtime started (detail: source, pipeline, profiles)
  kProfileSwitch,     ///< the switcher (or a command) changed the active profile; applied by SLAM
  kOutOfEnvelope,     ///< no eligible profile's bound covers the divergence; the most robust is used
  kBackInEnvelope,    ///< a profile covers the divergence again
  kCommandAccepted,
  kCommandRejected,
  kSlamFault,         ///< a SLAM stage threw or stalled past the watchdog timeout
  kPipelineRestarted, ///< the pipeline was re-initialised (after a fault, or a kReinit switch)
  kBatteryFallback,   ///< the battery reader failed or went stale; a conservative value is used
  kSourceEnded,       ///< the source reached its end
  kSourceFailed,      ///< the source failed for good; the run ends
  kStopped,           ///< the runtime stopped (detail: why); always the last event
  kNoEligibleProfile, ///< no profile meets the application's targets: all are treated as eligible
  kTrackingLost,      ///< SLAM lost tracking (first lost frame after tracked ones, or at the start)
  kTrackingRecovered, ///< SLAM tracks again after a loss (reason: how many frames were lost)
  kBadStamp,          ///< frames with unusable stamps were dropped (the first, then every 1000th)
  kStampJump,         ///< the stream's clock jumped by more than RuntimeOptions::max_stamp_step_s
  kDdsPeers,          ///< DDS readers of the runtime's topics came or went (reason: how many now)
  kProfilesWarning,   ///< at start: the profiles may not hold here (e.g. made for another camera)
};

[[nodiscard]] constexpr std::string_view to_string(EventKind k) {
  switch (k) {
    case EventKind::kStarted: return "started";
    case EventKind::kProfileSwitch: return "profile_switch";
    case EventKind::kOutOfEnvelope: return "out_of_envelope";
    case EventKind::kBackInEnvelope: return "back_in_envelope";
    case EventKind::kCommandAccepted: return "command_accepted";
    case EventKind::kCommandRejected: return "command_rejected";
    case EventKind::kSlamFault: return "slam_fault";
    case EventKind::kPipelineRestarted: return "pipeline_restarted";
    case EventKind::kBatteryFallback: return "battery_fallback";
    case EventKind::kSourceEnded: return "source_ended";
    case EventKind::kSourceFailed: return "source_failed";
    case EventKind::kStopped: return "stopped";
    case EventKind::kNoEligibleProfile: return "no_eligible_profile";
    case EventKind::kTrackingLost: return "tracking_lost";
    case EventKind::kTrackingRecovered: return "tracking_recovered";
    case EventKind::kBadStamp: return "bad_stamp";
    case EventKind::kStampJump: return "stamp_jump";
    case EventKind::kDdsPeers: return "dds_peers";
    case EventKind::kProfilesWarning: return "profiles_warning";
  }
  return "unknown";
}

/// Something the runtime did or that happened to it, with the numbers behind it. Fields that do
/// not apply to a kind keep their defaults (empty strings, NaN).
struct AdaptationEvent {
  EventKind kind = EventKind::kStarted;
  std::uint64_t sequence = 0;     ///< 0-based, increasing by one per event of a run (no gaps)
  double t_s = kNotComputed;      ///< source time of the frame that triggered it (NaN if none)
  std::int64_t frame_index = -1;  ///< that frame's index (-1 if none)
  std::int64_t wall_ns = 0;
  std::string from_profile;       ///< kProfileSwitch: before; otherwise the active profile
  std::string to_profile;         ///< kProfileSwitch: after
  std::string reason;             ///< one line: why (e.g. "delta_I 0.41 > bound 0.30 of 'fast'")
  double delta_I = kNotComputed;  ///< the divergence statistic that triggered it
  double delta_D = kNotComputed;
  double bound_I = kNotComputed;  ///< the bound it was compared with (of from_profile, or to)
  double bound_D = kNotComputed;
  std::string apply_cost;         ///< kProfileSwitch: "live", "resample" or "reinit"
  CommandKind command = CommandKind::kReleaseProfile;  ///< kCommand*: which command
  std::uint64_t command_id = 0;   ///< kCommand*: the sender's id
  std::string command_origin;     ///< kCommand*: the sender
};

// ---------------------------------------------------------------------------------------------
// State

/// Frame counters since the start of the run. Invariant once the run has drained:
/// frames_in == kept_by_gate + dropped_below_threshold + dropped_input_queue_full +
///              dropped_invalid + dropped_fixed_rate, and
/// kept_by_gate == processed + dropped_slam_queue_full + dropped_runtime_stopped.
struct FrameCounters {
  std::uint64_t frames_in = 0;            ///< frames pushed into the runtime
  std::uint64_t kept_by_gate = 0;         ///< gate said keep (every kept reason)
  std::uint64_t processed = 0;            ///< reached Pipeline::process (incl. failed ones)
  std::uint64_t dropped_below_threshold = 0;
  std::uint64_t dropped_input_queue_full = 0;
  std::uint64_t dropped_slam_queue_full = 0;
  std::uint64_t dropped_invalid = 0;
  std::uint64_t dropped_fixed_rate = 0;
  std::uint64_t dropped_runtime_stopped = 0;  ///< kept but never processed: the run stopped first
  std::uint64_t source_skipped = 0;       ///< bad frames the source skipped (never pushed)
  std::uint64_t slam_failures = 0;        ///< process() threw or stalled
  std::uint64_t tracking_lost = 0;        ///< process() returned kLost
  std::uint64_t profile_switches = 0;
};

/// A snapshot of the runtime, published on every change of profile / thresholds / pause state and
/// at a configurable period (RuntimeOptions::state_period_s).
struct RuntimeState {
  double t_s = kNotComputed;      ///< source time of the latest frame the gate decided on
  std::int64_t wall_ns = 0;
  Name active_profile;
  Name forced_profile;            ///< empty unless a force_profile command is in effect
  double tau_I = kNotComputed;    ///< thresholds in effect
  double tau_D = kNotComputed;
  double battery_soc = kNotComputed;  ///< state of charge [0, 1] as the gate sees it
  bool battery_fallback = false;  ///< the battery reader failed; soc is the conservative fallback
  double energy_used_j = 0.0;     ///< energy charged by the battery model so far
  double ate_target_m = kNotComputed;  ///< the application's ATE target (+inf: none)
  FrameCounters counters;
  std::uint32_t input_queue_depth = 0;
  std::uint32_t input_queue_capacity = 0;
  std::uint32_t slam_queue_depth = 0;
  std::uint32_t slam_queue_capacity = 0;
  /// SLAM's tracking quality on the last processed frame (slam::TrackingQuality; NaN: not
  /// measured or nothing processed yet) and whether tracking is lost now.
  double tracking_inlier_fraction = kNotComputed;
  double tracking_residual_m = kNotComputed;
  bool tracking_lost = false;
  bool out_of_envelope = false;   ///< no eligible profile covers the current divergence
  bool slam_stalled = false;      ///< a Pipeline::process call is past the watchdog timeout
  bool paused = false;            ///< gating paused by command (every frame kept)
  bool running = false;           ///< false once stop() has completed
};

}  // namespace slamadapt::runtime
