// Internal: the gate stage. Owns the input queue that push() fills, the gate thread, the divergence
// engine and the signatures of the reference (last kept) and previous frames, the frame gate, the
// profile switcher, the battery reader and the command inboxes. Per frame: divergence against the
// reference, battery, gate decision, switcher update on kept frames, hand-over to the SLAM stage;
// between frames: commands and the state snapshot.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "event_sink.hpp"
#include "frame_pool.hpp"
#include "latency_histogram.hpp"
#include "profile_table.hpp"
#include "slam_mailbox.hpp"
#include "slam_stage.hpp"
#include "stamp_check.hpp"
#include "slamadapt/policies/difficulty_watch.hpp"
#include "slamadapt/policies/frame_gate.hpp"
#include "slamadapt/policies/measure_combiner.hpp"
#include "slamadapt/policies/motion_model.hpp"
#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/runtime/core/queue.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"

namespace slamadapt::runtime::detail {

class GateStage {
 public:
  GateStage(const RuntimeOptions& options, const ProfileTable& profiles, BatteryReader& battery,
            FramePool& pool, EventSink& sink, SlamMailbox& from_slam, SlamStage& slam);
  GateStage(const GateStage&) = delete;
  GateStage& operator=(const GateStage&) = delete;
  ~GateStage();

  /// Before start().
  void add_command_inbox(std::shared_ptr<CommandInbox> inbox);
  void start();
  /// No more frames: push() refuses from now on. Any thread.
  void close_input() { input_.close(); }
  /// Joins the gate thread after it drained the input queue; then closes nothing else.
  void join();

  /// See Runtime::push. Any thread.
  PushResult push(Frame&& frame);
  /// See Runtime::submit. Any thread.
  CommandResult submit(const Command& command, bool running);

  /// The profile the gate asks for (any thread).
  [[nodiscard]] std::uint32_t active() const { return active_.load(); }

  // After join() (the caller's thread owns the stage's state then):
  /// Charges the last processed frames, reads the battery once more, publishes the final state.
  void finish(bool running);
  [[nodiscard]] double first_t_s() const { return have_first_t_ ? first_t_s_ : 0.0; }
  [[nodiscard]] bool have_frames() const { return have_first_t_; }
  [[nodiscard]] double last_t_s() const { return last_t_s_; }
  [[nodiscard]] double last_soc() const { return last_soc_; }
  [[nodiscard]] double frame_energy_total_j() const { return frame_energy_total_; }
  [[nodiscard]] LatencyStats gate_work_ms() const { return gate_work_hist_->stats(); }
  [[nodiscard]] LatencyStats gate_cpu_ms() const { return gate_cpu_hist_->stats(); }
  [[nodiscard]] LatencyStats decision_latency_ms() const { return decision_hist_->stats(); }
  /// Publishes the state now (gate thread, or the caller after join()).
  void publish_state(bool force, bool running = true);

 private:
  /// One frame's comparisons (gate_frame.cpp): against the reference and the frame before.
  struct Comparison {
    Divergence against_reference;
    policies::Divergence reference{kNotComputed, kNotComputed};    ///< the bounds' quantity
    policies::Divergence consecutive{kNotComputed, kNotComputed};
    double measure = kNotComputed;  ///< the budget gate's measure
  };

  void gate_loop();
  void gate_frame(const InputEntry& entry);
  /// Stamps, the first / last frame time, SLAM's reset request; false when the frame was dropped.
  [[nodiscard]] bool begin_frame(const InputEntry& entry, const Frame& frame);
  [[nodiscard]] Comparison compare(const FrameSignature& sig, const Frame& frame, FrameDecision& d);
  /// The gate's decision and what follows from it (reference, switcher, counters); true: keep.
  [[nodiscard]] bool decide(const InputEntry& entry, const Frame& frame, const Comparison& c,
                            int cur, FrameDecision& d);
  /// Fills the decision's profile and timing columns and posts it.
  void post_decision(Notice&& n, const InputEntry& entry, std::int64_t t0, double cpu0_ms,
                     std::int64_t waited_ns);
  /// Checks the frame's stamp (gate_stage_stamps.cpp): false when the frame was dropped for it
  /// (its decision posted, its slot released); reports jumps.
  [[nodiscard]] bool screen_stamp(const InputEntry& entry, const Frame& frame);
  void report_input_drops();
  /// Posts the decision of a frame dropped before the gate looked at it.
  void post_drop(const DropNote& note, DecisionReason reason);
  void take_commands();
  [[nodiscard]] CommandResult check_command(const Command& c) const;
  void answer_command(const Command& c, const CommandResult& r, double t_s);
  void apply_command(const Command& c);
  void update_switcher(const Frame& frame, const policies::Divergence& div);
  void watch_difficulty(const Frame& frame, const FrameDecision& d);
  void hold_profile_budget();
  void report_switch_event(const policies::SwitchEvent& ev, std::int64_t frame_index);
  void absorb_energy();
  void read_battery(double t_s);
  void take_slam_reports();
  void wait_for_slam_reports();
  [[nodiscard]] MotionHint predicted_motion(double t_ref_s, double t_cur_s) const;
  /// The budget measures' values in dv, in options_.budget_measures' order (into budget_values_).
  std::span<const std::optional<double>> budget_values(const Divergence& dv);

  const RuntimeOptions& options_;
  const ProfileTable& profiles_;
  BatteryReader& battery_;
  FramePool& pool_;
  EventSink& sink_;
  SlamMailbox& from_slam_;  ///< what SLAM tells the gate: reports, energy, reset, stall, stop
  SlamStage& slam_;         ///< the SLAM queue: enqueue, its depth (the backlog)

  BoundedQueue<InputEntry> input_;
  BoundedQueue<DropNote> input_drops_;
  BoundedQueue<Command> commands_;
  std::vector<std::shared_ptr<CommandInbox>> inboxes_;
  std::thread thread_;
  std::atomic<std::uint64_t> next_sequence_{0};
  std::atomic<std::uint32_t> active_{0};

  // Gate thread only.
  DivergenceEngine engine_;
  policies::FrameGate gate_;
  std::unique_ptr<policies::ProfileSwitcher> switcher_;
  std::optional<policies::DifficultyWatch> difficulty_;  // RuntimeOptions::difficulty_check
  std::array<FrameSignature, 3> signatures_;
  StampCheck stamps_;
  std::uint64_t bad_stamps_ = 0;
  MeasureSet ref_measures_, prev_measures_;  // what each comparison computes (constructor)
  int ref_ = -1;   // signature of the last kept frame (the reference)
  int prev_ = -1;  // signature of the previous gated frame (consecutive divergence)
  double first_t_s_ = 0.0;
  bool have_first_t_ = false;
  double last_t_s_ = kNotComputed;
  double last_soc_ = kNotComputed;
  bool battery_fallback_ = false;
  bool out_of_envelope_ = false;
  policies::Thresholds last_tau_{kNotComputed, kNotComputed};
  std::int64_t last_state_ns_ = 0;
  double frame_energy_total_ = 0.0;
  std::unique_ptr<LatencyHistogram> gate_work_hist_, gate_cpu_hist_, decision_hist_;

  // Budget mode: the motion model from SLAM's tracked poses, and the combination of measures of
  // different units (policies).
  bool budget_mode_ = false;
  bool path_rule_ = false;  // budget mode on BudgetRule::kPath
  std::size_t budget_profile_ = static_cast<std::size_t>(-1);  ///< whose budget the gate holds
  std::uint64_t handed_to_slam_ = 0;   // kept frames enqueued for SLAM
  std::uint64_t reports_taken_ = 0;    // SLAM reports consumed
  policies::TrackingQuality last_tracking_;  // of the last report, for the state
  policies::ConstantVelocityModel motion_;
  policies::MeasureCombiner combiner_;
  std::array<std::optional<double>, policies::MeasureCombiner::kMaxMeasures> budget_values_{};
};

}  // namespace slamadapt::runtime::detail
