// The runtime: sits between a frame source and a SLAM pipeline, drops frames that carry too little
// new information for the battery and the SLAM backlog, switches the pipeline between Pareto
// profiles, and tells observers what it does. push() (any thread) -> input queue -> gate thread
// (divergence, FrameGate, ProfileSwitcher, battery, commands) -> SLAM queue -> SLAM thread (owns
// the pipeline, applies profile switches at frame boundaries) -> notifier thread -> observers; a
// watchdog thread reports stalled process() calls. stop() (or the destructor) joins every thread
// and drains the queues. Observers run on the notifier thread only: a slow one cannot stall a frame
// (frame notices drop oldest, counted; events are never dropped). Queues are bounded: live, a full
// queue drops its oldest frame; block_when_full (offline), push() and the gate wait. A caller that
// refills one Frame reaches a steady state without allocation. A SLAM fault (a throw, or a call
// past slam_watchdog_timeout_s) is reported, then FaultPolicy applies. Method: docs/runtime.md,
// "How the runtime works" and "Faults".
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/policies/battery.hpp"
#include "slamadapt/policies/difficulty_watch.hpp"
#include "slamadapt/policies/frame_gate.hpp"
#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/core/events.hpp"
#include "slamadapt/base/frame.hpp"
#include "slamadapt/base/threads.hpp"
#include "slamadapt/runtime/sources/source.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::runtime {

class BatteryReader;

/// What the runtime does after a SLAM fault (a throwing or stalled process call).
enum class FaultPolicy {
  kRestartPipeline,  ///< Pipeline::start at the last good pose with the active profile; go on
  kStop,             ///< end the run (outputs and summary are still written)
};
/// "restart", "stop" (`run --on-fault`).
[[nodiscard]] std::string_view to_string(FaultPolicy policy);
[[nodiscard]] std::optional<FaultPolicy> parse_fault_policy(std::string_view name);
inline constexpr const char* kFaultPolicyNames = "restart or stop";

/// policies::GateOptions{} with the budget's rule the product's default, BudgetRule::kPath (chosen
/// with budget_measures' default by measurement on tum_fr1_rpy, docs/results-gate.md).
[[nodiscard]] policies::GateOptions default_gate_options();

struct RuntimeOptions {
  /// Frames waiting between push() and the gate (>= 1). Small: a live stream should be gated fresh.
  std::size_t input_queue_capacity = 4;
  /// Kept frames waiting for SLAM (>= 1). Its fill fraction is the gate's backlog input.
  std::size_t slam_queue_capacity = 2;
  /// false (live): queues drop their oldest frame when full, push() never waits.
  /// true (offline playback): push() and the gate wait for room; nothing is dropped for lack of it.
  bool block_when_full = false;

  /// The gate, including its mode: the divergence rule (the product), every frame, or 1 in K.
  policies::GateOptions gate = default_gate_options();
  DivergenceOptions divergence;
  /// Which intensity measure is delta_I for the gate and the switcher (must be in
  /// divergence.measures). The profiles' M_I must be in the same measure. Default: the paper's KL.
  Measure intensity_measure = Measure::kIntensityKl;
  /// GateMode::kBudget: the measures (against the last kept frame) whose combination is the gate's
  /// measure. With several, each is divided by its running typical change between consecutive
  /// frames and the largest ratio is the measure (docs/runtime.md); they are added to
  /// divergence.measures. `flow` uses the motion SLAM predicts (constant velocity from its last
  /// two tracked poses). With gate.budget.rule = BudgetRule::kPath (spec suffix @path; the
  /// default) the measures are taken frame to frame instead (each frame against the one before
  /// it), and the budget adds them up as a path. Default `align` on the path rule, chosen by
  /// measurement on tum_fr1_rpy (docs/results-gate.md); below 320x240 align has too few pixels and
  /// is never measured, and the path rule is then the throttle at the budget.
  std::vector<Measure> budget_measures{Measure::kAlign};

  /// Automatic profile switching. Off: the initial profile stays unless a command forces another.
  bool switching = true;
  /// The switcher's statistic (window, quantile) is switcher.statistic_spec(); this is its stride:
  /// each kept frame's divergence against the previous kept frame (default) or against the
  /// previous input frame. A profile file's bounds must be in the same measure, stride and
  /// statistic (run_divergence(), profiles::divergence_mismatch).
  policies::DivergenceStride switcher_stride = policies::DivergenceStride::kKept;
  policies::SwitcherOptions switcher;
  /// GateMode::kBudget: a profile's keep_fraction (the budget it was measured at) is the gate's
  /// budget while it is active; gate.budget.keep_fraction is used for profiles without one. false:
  /// gate.budget.keep_fraction always (`slamadapt run` sets false when --keep-fraction or
  /// --max-slam-fps is given: a budget the user states wins).
  bool profile_keep_fractions = true;
  policies::ApplicationTargets targets;
  /// Profile to start with (by name); empty: the switcher's choice (the cheapest eligible one).
  std::string initial_profile;

  /// Start the pipeline at the first frame's ground-truth pose when it has one (else identity).
  bool start_at_ground_truth = true;

  /// Frame stamps. A frame whose stamp is not finite, beyond 1e10 s or not after the last accepted
  /// one is dropped (DecisionReason::kBadStamp, counted as invalid, reported by a kBadStamp event).
  /// A step longer than this (seconds, > 0) is a jump: the frame is gated as usual, a kStampJump
  /// event reports it, and the battery's clock does not run over the gap (a paused recording or a
  /// clock jump is no time spent on the battery).
  double max_stamp_step_s = 10.0;

  /// A process() call running longer than this is reported as stalled (seconds, > 0). It cannot be
  /// cancelled: frames keep being gated meanwhile and its result is discarded when it returns.
  double slam_watchdog_timeout_s = 5.0;
  FaultPolicy on_slam_fault = FaultPolicy::kRestartPipeline;
  int max_pipeline_restarts = 10;  ///< after this many restarts a further fault stops the run

  /// Energy charged to the battery per processed frame: the active profile's measured energy per
  /// frame, else its time_per_frame_ms at battery processing power; when the profile has neither
  /// (e.g. the fallback default profile), the frame's measured SLAM time at that power.
  policies::SimulatedBatteryOptions energy_model;

  /// Commands from submit() are validated and applied (true) or all rejected (false).
  bool accept_commands = true;
  /// RuntimeState is published on every change and at least this often (seconds of wall time).
  double state_period_s = 0.5;
  /// Frame notices (decisions, poses) waiting for observers; full: drop oldest (live) or wait.
  std::size_t notice_queue_capacity = 4096;

  /// Where the runtime's threads run (threads.hpp): gate = the gate stage and the notifier, slam =
  /// the SLAM thread, its watchdog and the pipeline's worker threads (they follow the SLAM
  /// thread's CPUs). Empty: unpinned. Every CPU must be one the process may use (validate()).
  CpuAffinity cpu_affinity;

  /// Posted as profiles_warning events right after the started event (e.g. the profile file was
  /// made for another camera: run_request.hpp).
  std::vector<std::string> start_notes;
  /// The camera the profiles were measured with, checked against the first frame pushed: set by
  /// resolve_run when the source knew no camera before its first frame (`dds:`). A mismatch
  /// (profiles::camera_mismatch) is a profiles_warning event; with `strict` that frame is refused
  /// and the run stops (StopReason::kProfilesRefused).
  struct FirstFrameCameraCheck {
    bool enabled = false;
    profiles::CameraInfo camera;  ///< the file's (empty: the file does not say)
    std::string file;             ///< the file's name, for the messages
    bool strict = false;
  };
  FirstFrameCameraCheck camera_check;
  /// The difficulty range the profiles were validated on (a file's `difficulty:`; resolve_run
  /// sets it): when the stream's consecutive-frame divergence leaves it for a whole window
  /// (policies::DifficultyWatch against the recording's max), a profiles_warning event names the
  /// file, the component and both values, once per component. The run goes on.
  struct DifficultyCheck {
    bool enabled = false;
    policies::DifficultyLimits limits;  ///< the recording's max per component
    std::string file;
  };
  DifficultyCheck difficulty_check;
  /// Throws std::invalid_argument naming every field that is out of range (one line each).
  void validate() const;
};

/// What a run with `options` compares with the profiles' bounds: intensity_measure / depth_kl, the
/// switcher's stride and statistic (for profiles::divergence_mismatch).
[[nodiscard]] profiles::RunDivergence run_divergence(const RuntimeOptions& options);

/// Receives what the runtime does. Called on the runtime's notifier thread only (one at a time, in
/// the order added); must not call back into Runtime::stop().
class RuntimeObserver {
 public:
  virtual ~RuntimeObserver() = default;
  virtual void on_decision(const FrameDecision& /*decision*/) {}
  virtual void on_pose(const FramePose& /*pose*/) {}
  virtual void on_event(const AdaptationEvent& /*event*/) {}
  virtual void on_state(const RuntimeState& /*state*/) {}
};

/// An observer made of callbacks (any may be empty).
struct CallbackObserver final : RuntimeObserver {
  std::function<void(const FrameDecision&)> decision;
  std::function<void(const FramePose&)> pose;
  std::function<void(const AdaptationEvent&)> event;
  std::function<void(const RuntimeState&)> state;
  void on_decision(const FrameDecision& d) override { if (decision) decision(d); }
  void on_pose(const FramePose& p) override { if (pose) pose(p); }
  void on_event(const AdaptationEvent& e) override { if (event) event(e); }
  void on_state(const RuntimeState& s) override { if (state) state(s); }
};

/// Where commands come from besides submit() (e.g. the DDS bridge's inbox). Polled by the gate
/// thread between frames; must not block.
class CommandInbox {
 public:
  virtual ~CommandInbox() = default;
  /// Takes the oldest pending command; false when there is none.
  [[nodiscard]] virtual bool pop(Command& out) = 0;
  /// Takes the oldest answer the inbox gave itself (a command it refused before the runtime saw
  /// it: unknown kind, queue full, rate limit, commands disabled); the runtime reports it as its
  /// own event (events.jsonl, observers). False when there is none.
  [[nodiscard]] virtual bool pop_answer(AdaptationEvent& /*out*/) { return false; }
};

/// Latency and cost distribution of one quantity over a run (milliseconds).
struct LatencyStats {
  std::size_t count = 0;
  double mean_ms = 0.0;
  double p50_ms = 0.0;
  double p99_ms = 0.0;
  double max_ms = 0.0;
  double total_ms = 0.0;
};

/// Why a run ended.
enum class StopReason {
  kRequested,     ///< stop() / finish() by the embedding code (or SIGINT in the CLI)
  kSourceEnded,   ///< run_source(): the source reached its end
  kSourceFailed,  ///< run_source(): the source failed for good
  kSlamFault,     ///< FaultPolicy::kStop (or too many restarts)
  kProfilesRefused,  ///< the first frame's camera is not the profiles' (camera_check.strict)
};
[[nodiscard]] std::string_view to_string(StopReason r);

/// What a run did, returned by stop().
struct RunSummary {
  StopReason stop_reason = StopReason::kRequested;
  std::string stop_detail;          ///< one line: the source's or the fault's message
  FrameCounters counters;
  std::uint64_t pipeline_restarts = 0;
  std::uint64_t notices_dropped = 0;  ///< frame notices observers never saw (slow observers)
  std::vector<std::uint64_t> frames_per_profile;  ///< processed frames, indexed like profiles()
  std::string final_profile;
  /// The camera of the first frame pushed: size and intrinsics (empty when none was pushed).
  profiles::CameraInfo camera;
  double stream_duration_s = 0.0;   ///< last minus first frame time
  double wall_duration_s = 0.0;     ///< start() to stop()
  LatencyStats slam_ms;             ///< Pipeline::process per processed frame
  LatencyStats slam_cpu_ms;         ///< the SLAM thread's CPU time in it (FramePose::slam_cpu_ms)
  LatencyStats gate_work_ms;        ///< divergence + decision per gated frame (the runtime's work)
  /// The gate thread's CPU time for the same (gate_work_ms without the time it was preempted).
  LatencyStats gate_cpu_ms;
  LatencyStats decision_latency_ms; ///< push() to decision
  LatencyStats pose_latency_ms;     ///< push() to pose, processed frames
  double energy_used_j = 0.0;       ///< the battery model's (NaN when the reader does not know)
  double frame_energy_j = 0.0;      ///< energy charged for processed frames (energy_model)
  double final_state_of_charge = kNotComputed;
  std::string battery;              ///< BatteryReader::describe()
};

/// What push() did with a frame.
enum class PushResult {
  kQueued,               ///< in the input queue
  kQueuedDroppedOldest,  ///< in the input queue; the oldest queued frame was dropped (counted)
  kDropped,              ///< taken and dropped at once: every pool slot in flight (counted)
  kRefused,              ///< not started, or stopping: the frame was not taken (still the caller's)
};

class Runtime {
 public:
  /// Takes ownership of the pipeline (not started yet) and the battery reader (nullptr: a fixed
  /// full battery). `profiles` empty: one profile "default" with the pipeline's default parameters
  /// and no bound (RunSummary and the kStarted event say so). Validates everything: options,
  /// profile parameters against the pipeline (slam::ParamError), the initial profile's name, the
  /// switcher's inputs (std::invalid_argument).
  Runtime(RuntimeOptions options, std::unique_ptr<slam::Pipeline> pipeline,
          std::vector<profiles::Profile> profiles, std::unique_ptr<BatteryReader> battery = nullptr);
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;
  /// stop() if still running.
  ~Runtime();

  /// Before start(): adds an observer (shared: the caller may keep a handle to read it later).
  void add_observer(std::shared_ptr<RuntimeObserver> observer);
  /// Before start(): a second command inbox polled by the gate thread (e.g. the DDS bridge's).
  void add_command_inbox(std::shared_ptr<CommandInbox> inbox);

  /// Starts the threads. Throws std::logic_error when called twice.
  void start();

  /// Hands one frame to the runtime. Never waits unless block_when_full. On return `frame` holds
  /// the buffers of an older frame (content unspecified): refill it. Thread-safe, but frames must
  /// come in time order from one producer for the gate to make sense.
  PushResult push(Frame&& frame);

  /// Validates and queues a command for the gate thread; the answer also comes as an event.
  /// Any thread. Rejected at once when invalid or when commands are disabled.
  CommandResult submit(const Command& command);

  /// Posts an event from a part outside the runtime's stages (the DDS bridge's peers coming and
  /// going) to the observers, stamped with the sequence and wall time like the others. Any thread.
  /// False (nothing posted) before start() and once stop() has begun: kStopped stays the last event.
  bool report_event(AdaptationEvent event);

  /// Ends the run: no more frames are taken, what is queued is gated and processed (drain), every
  /// thread is joined, the final state and the kStopped event reach the observers. Idempotent.
  RunSummary stop(StopReason reason = StopReason::kRequested, std::string detail = {});

  /// Pulls `source` on the calling thread, pushing every frame, until the source ends or fails,
  /// `interrupt` becomes true, or the runtime stops itself (fault). Then stop()s with the matching
  /// reason and returns the summary. Starts the runtime if needed. Skipped frames are counted.
  RunSummary run_source(FrameSource& source, const std::atomic<bool>* interrupt = nullptr);

  /// True once the runtime stopped itself (FaultPolicy::kStop) or stop() ran.
  [[nodiscard]] bool stopping() const;
  /// The latest state (any thread; copies a snapshot under a lock).
  [[nodiscard]] RuntimeState state() const;
  [[nodiscard]] const std::vector<profiles::Profile>& profiles() const;
  [[nodiscard]] const RuntimeOptions& options() const;
  /// True when no profile was given and the pipeline's defaults are used.
  [[nodiscard]] bool using_default_profile() const;
  /// After stop() (the SLAM thread is joined): writes the pipeline's fused map as a PLY file
  /// (slam::Pipeline::export_map). Throws std::logic_error while running, std::runtime_error when
  /// the file cannot be written.
  void export_map(const std::string& ply_path) const;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamadapt::runtime
