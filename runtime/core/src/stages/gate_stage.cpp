#include "gate_stage.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <thread>

#include "slamadapt/base/threads.hpp"

namespace slamadapt::runtime::detail {
namespace {

DivergenceOptions engine_options(const RuntimeOptions& o) {
  DivergenceOptions d = o.divergence;
  if (o.gate.mode == policies::GateMode::kBudget) {
    for (const Measure m : o.budget_measures) d.measures.add(m);
  }
  return d;
}

std::string format(const char* fmt, double a, double b, double c, double d) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

}  // namespace

GateStage::GateStage(const RuntimeOptions& options, const ProfileTable& profiles,
                     BatteryReader& battery, FramePool& pool, EventSink& sink,
                     SlamMailbox& from_slam, SlamStage& slam)
    : options_(options),
      profiles_(profiles),
      battery_(battery),
      pool_(pool),
      sink_(sink),
      from_slam_(from_slam),
      slam_(slam),
      input_(options.input_queue_capacity),
      input_drops_(256),
      commands_(64),
      engine_(engine_options(options)),
      gate_(options.gate),
      stamps_(options.max_stamp_step_s),
      gate_work_hist_(std::make_unique<LatencyHistogram>()),
      gate_cpu_hist_(std::make_unique<LatencyHistogram>()),
      decision_hist_(std::make_unique<LatencyHistogram>()),
      combiner_(std::clamp<std::size_t>(options.budget_measures.size(), 1,
                                        policies::MeasureCombiner::kMaxMeasures)) {
  std::optional<std::size_t> initial;
  if (!options_.initial_profile.empty()) {
    const auto& names = profiles_.names;
    const auto it = std::find(names.begin(), names.end(), options_.initial_profile);
    if (it == names.end()) {
      throw std::invalid_argument("RuntimeOptions.initial_profile: no profile named '" +
                                  options_.initial_profile + "'");
    }
    initial = static_cast<std::size_t>(it - names.begin());
  }
  switcher_ = std::make_unique<policies::ProfileSwitcher>(
      profiles_.switcher_points(), options_.targets, options_.switcher, initial);
  switcher_->set_switch_costs(profiles_.costs);
  if (options_.difficulty_check.enabled) difficulty_.emplace(options_.difficulty_check.limits);
  active_.store(static_cast<std::uint32_t>(switcher_->active()));
  budget_mode_ = options_.gate.mode == policies::GateMode::kBudget;
  path_rule_ = budget_mode_ && options_.gate.budget.rule == policies::BudgetRule::kPath;
  // Each measure once per frame: the budget's measures against the frame they are judged against
  // (the frame before on the path rule, the last kept frame otherwise); against the other one only
  // what the log and the switcher read (the intensity measure and depth).
  const MeasureSet all = engine_.options().measures;
  const MeasureSet logged{options_.intensity_measure, Measure::kDepthKl};
  ref_measures_ = path_rule_ ? logged : all;
  prev_measures_ = (budget_mode_ && !path_rule_) ? logged : all;
}

GateStage::~GateStage() {
  close_input();
  join();
}

void GateStage::add_command_inbox(std::shared_ptr<CommandInbox> inbox) {
  if (inbox) inboxes_.push_back(std::move(inbox));
}

void GateStage::start() {
  last_state_ns_ = steady_ns();
  thread_ = std::thread([this] {
    name_this_thread("sa-gate");
    (void)pin_this_thread(options_.cpu_affinity.gate);  // checked by RuntimeOptions::validate
    gate_loop();
  });
}

void GateStage::join() {
  if (thread_.joinable()) thread_.join();
}

PushResult GateStage::push(Frame&& frame) {
  if (input_.closed()) return PushResult::kRefused;
  const std::int64_t arrival = steady_ns();
  RunCounters& c = sink_.counters();
  std::uint32_t slot = 0;
  if (!pool_.acquire(slot)) {
    // Only possible with several producers pushing at once: every slot is in flight.
    const std::uint64_t seq = next_sequence_.fetch_add(1);
    c.frames_in.fetch_add(1);
    c.dropped_input.fetch_add(1);
    (void)input_drops_.try_push(DropNote{seq, frame.t_s, frame.index, arrival});
    return PushResult::kDropped;
  }
  std::swap(pool_[slot], frame);
  const std::uint64_t seq = next_sequence_.fetch_add(1);
  InputEntry entry{slot, seq, arrival};
  if (options_.block_when_full) {
    if (input_.push_wait(std::move(entry)) == PushStatus::kClosed) {
      std::swap(pool_[slot], frame);
      pool_.release(slot);
      return PushResult::kRefused;
    }
    c.frames_in.fetch_add(1);
    return PushResult::kQueued;
  }
  InputEntry dropped;
  const PushStatus st = input_.push_drop_oldest(std::move(entry), dropped);
  if (st == PushStatus::kClosed) {
    std::swap(pool_[slot], frame);
    pool_.release(slot);
    return PushResult::kRefused;
  }
  c.frames_in.fetch_add(1);
  if (st == PushStatus::kDroppedOldest) {
    const Frame& old = pool_[dropped.slot];
    c.dropped_input.fetch_add(1);
    (void)input_drops_.try_push(DropNote{dropped.sequence, old.t_s, old.index, dropped.arrival_ns});
    pool_.release(dropped.slot);
    return PushResult::kQueuedDroppedOldest;
  }
  return PushResult::kQueued;
}

CommandResult GateStage::check_command(const Command& c) const {
  if (!options_.accept_commands) return {false, "commands are disabled by configuration"};
  return validate(c, profiles_.names);
}

CommandResult GateStage::submit(const Command& c, bool running) {
  CommandResult r = check_command(c);
  if (r && !running) r = {false, "the runtime is not running"};
  if (r && !commands_.try_push(Command(c))) r = {false, "command queue full (64 pending); try again"};
  if (!r) answer_command(c, r, kNotComputed);  // not the gate thread: no frame time
  return r;
}

void GateStage::answer_command(const Command& c, const CommandResult& r, double t_s) {
  AdaptationEvent e;
  e.kind = r.accepted ? EventKind::kCommandAccepted : EventKind::kCommandRejected;
  e.t_s = t_s;
  e.from_profile = profiles_.names[active_.load()];
  e.reason = r.accepted ? std::string(to_string(c.kind)) : r.reason;
  e.command = c.kind;
  e.command_id = c.id;
  e.command_origin = c.origin;
  if (c.kind == CommandKind::kForceProfile) e.to_profile = c.profile;
  sink_.post_event(std::move(e));
}

void GateStage::publish_state(bool force, bool running) {
  const std::int64_t now = steady_ns();
  if (!force && ms_between(last_state_ns_, now) < options_.state_period_s * 1e3) return;
  last_state_ns_ = now;
  RuntimeState s;
  s.t_s = last_t_s_;
  s.wall_ns = wall_ns();
  s.active_profile = profiles_.names[active_.load()];
  if (switcher_->forced()) s.forced_profile = profiles_.names[switcher_->active()];
  s.tau_I = last_tau_.intensity;
  s.tau_D = last_tau_.depth;
  s.battery_soc = last_soc_;
  s.battery_fallback = battery_fallback_;
  const double known = battery_.energy_used_j();
  s.energy_used_j = std::isnan(known) ? frame_energy_total_ : known;
  s.ate_target_m = switcher_->targets().max_ate_m;
  s.counters = sink_.counters().snapshot();
  s.input_queue_depth = static_cast<std::uint32_t>(input_.size());
  s.input_queue_capacity = static_cast<std::uint32_t>(input_.capacity());
  s.slam_queue_depth = static_cast<std::uint32_t>(slam_.queue_depth());
  s.slam_queue_capacity = static_cast<std::uint32_t>(slam_.queue_capacity());
  s.tracking_inlier_fraction = last_tracking_.inlier_fraction;
  s.tracking_residual_m = last_tracking_.residual_m;
  s.tracking_lost = last_tracking_.lost;
  s.out_of_envelope = out_of_envelope_;
  s.paused = gate_.paused();
  s.running = running;
  s.slam_stalled = from_slam_.stalled();
  sink_.post_state(s);
}

void GateStage::finish(bool running) {
  absorb_energy();
  if (std::isfinite(last_t_s_)) last_soc_ = battery_.read(stamps_.battery_time(last_t_s_)).state_of_charge;
  publish_state(true, running);
}

void GateStage::gate_loop() {
  for (;;) {
    InputEntry entry;
    const PopStatus st = input_.pop(entry, std::chrono::milliseconds(20));
    report_input_drops();
    take_commands();
    if (st == PopStatus::kClosed) break;
    if (st == PopStatus::kValue) gate_frame(entry);
    publish_state(false);
  }
  report_input_drops();
}

void GateStage::report_input_drops() {
  DropNote note;
  while (input_drops_.try_pop(note) == PopStatus::kValue) {
    post_drop(note, DecisionReason::kInputQueueFull);
  }
}

void GateStage::post_drop(const DropNote& note, DecisionReason reason) {
  Notice n;
  n.kind = Notice::Kind::kDecision;
  FrameDecision& d = n.decision;
  d.t_s = note.t_s;
  d.index = note.index;
  d.sequence = note.sequence;
  d.kept = false;
  d.reason = reason;
  d.active_profile = profiles_.names[active_.load()];
  d.battery_soc = last_soc_;
  d.decision_latency_ms = ms_between(note.arrival_ns, steady_ns());
  d.wall_ns = wall_ns();
  sink_.post_notice(std::move(n));
}

void GateStage::take_commands() {
  Command c;
  while (commands_.try_pop(c) == PopStatus::kValue) apply_command(c);
  for (auto& inbox : inboxes_) {
    AdaptationEvent answer;
    while (inbox->pop_answer(answer)) {
      answer.t_s = last_t_s_;
      answer.from_profile = profiles_.names[active_.load()];
      sink_.post_event(std::move(answer));
      answer = AdaptationEvent{};
    }
    while (inbox->pop(c)) {
      const CommandResult r = check_command(c);
      if (!r) {
        answer_command(c, r, last_t_s_);
        continue;
      }
      apply_command(c);
    }
  }
}

void GateStage::apply_command(const Command& c) {
  answer_command(c, {true, {}}, last_t_s_);
  switch (c.kind) {
    case CommandKind::kForceProfile: {
      const auto index = switcher_->find(c.profile);
      if (!index) break;  // validated before; profiles never change during a run
      report_switch_event(switcher_->force(*index, last_t_s_), -1);
      break;
    }
    case CommandKind::kReleaseProfile:
      if (const auto ev = switcher_->release(last_t_s_)) report_switch_event(*ev, -1);
      break;
    case CommandKind::kSetAteTarget: {
      policies::ApplicationTargets t = switcher_->targets();
      t.max_ate_m = c.ate_target_m;
      for (const auto& ev : switcher_->set_targets(t, last_t_s_)) report_switch_event(ev, -1);
      break;
    }
    case CommandKind::kPauseGating: gate_.set_paused(true); break;
    case CommandKind::kResumeGating: gate_.set_paused(false); break;
  }
  active_.store(static_cast<std::uint32_t>(switcher_->active()));
  publish_state(true);
}

void GateStage::report_switch_event(const policies::SwitchEvent& ev, std::int64_t frame_index) {
  AdaptationEvent e;
  e.t_s = ev.t_s;
  e.frame_index = frame_index;
  e.from_profile = profiles_.names[ev.from];
  e.to_profile = profiles_.names[ev.to];
  e.delta_I = ev.statistic.intensity;
  e.delta_D = ev.statistic.depth;
  const bool up = ev.reason == policies::SwitchReason::kBoundExceeded ||
                  ev.reason == policies::SwitchReason::kOutOfEnvelope;
  const policies::MsBound& bound = up ? ev.from_bound : ev.to_bound;
  e.bound_I = bound.intensity;
  e.bound_D = bound.depth;
  std::string why = policies::to_string(ev.reason);
  if (ev.switched) {
    e.kind = EventKind::kProfileSwitch;
    e.apply_cost = policies::to_string(ev.cost);
    sink_.counters().switches.fetch_add(1);
    if (up) {
      why += format(": s = (%.4g, %.4g) outside the bound (%.4g, %.4g) of the active profile",
                    ev.statistic.intensity, ev.statistic.depth, ev.from_bound.intensity,
                    ev.from_bound.depth);
    } else if (ev.reason == policies::SwitchReason::kCalm) {
      why += format(": s = (%.4g, %.4g) well inside the bound (%.4g, %.4g) of a cheaper profile",
                    ev.statistic.intensity, ev.statistic.depth, ev.to_bound.intensity,
                    ev.to_bound.depth);
      why += format(" for %.3g s", ev.calm_s, 0, 0, 0);
    }
  } else if (ev.reason == policies::SwitchReason::kOutOfEnvelope) {
    e.kind = EventKind::kOutOfEnvelope;
    out_of_envelope_ = true;
  } else if (ev.reason == policies::SwitchReason::kBackInEnvelope) {
    e.kind = EventKind::kBackInEnvelope;
    out_of_envelope_ = false;
  } else if (ev.reason == policies::SwitchReason::kNoEligibleProfile) {
    e.kind = EventKind::kNoEligibleProfile;
    why += ": no profile meets the application's targets; all are treated as eligible";
  } else {
    return;  // e.g. force() of the profile that already was active: nothing happened
  }
  e.reason = std::move(why);
  sink_.post_event(std::move(e));
}

void GateStage::absorb_energy() {
  double energy_j = 0.0;
  double t_s = 0.0;
  if (from_slam_.take_energy(energy_j, t_s)) {
    battery_.on_frame_processed(stamps_.battery_time(t_s), energy_j);
    frame_energy_total_ += energy_j;
  }
}

void GateStage::read_battery(double t_s) {
  absorb_energy();
  const BatteryReading r = battery_.read(stamps_.battery_time(t_s));
  last_soc_ = r.state_of_charge;
  const bool fallback = r.status == BatteryStatus::kFallback;
  if (fallback == battery_fallback_) return;
  battery_fallback_ = fallback;
  AdaptationEvent e;
  e.kind = EventKind::kBatteryFallback;
  e.t_s = t_s;
  e.from_profile = profiles_.names[active_.load()];
  if (fallback) {
    const std::string detail = battery_.last_error();
    e.reason = std::string("battery reading failed (") + r.note + (detail.empty() ? "" : ": ") +
               detail + "); using the conservative level " + std::to_string(r.state_of_charge);
  } else {
    e.reason = "battery readings valid again";
  }
  sink_.post_event(std::move(e));
  publish_state(true);
}

// SLAM's reports since the last frame: the tracking guard's input and the motion model.
void GateStage::take_slam_reports() {
  SlamMailbox::TrackingReport r;
  while (from_slam_.take_report(r)) {
    ++reports_taken_;
    gate_.report_tracking(r.quality);
    last_tracking_ = r.quality;
    if (r.good) motion_.add_tracked_pose(r.T_world_cam, r.t_s);
  }
}

// Offline playback (block_when_full) with the budget gate: wait until SLAM has reported every frame
// handed to it, so that the closed loop (tracking guard, SLAM's motion prediction) sees the same
// reports whatever the threads' timing, and an offline run is repeatable. Live, the gate never
// waits: it uses the reports that have arrived. Bounded by the SLAM watchdog's timeout.
void GateStage::wait_for_slam_reports() {
  const std::int64_t deadline =
      steady_ns() + static_cast<std::int64_t>(options_.slam_watchdog_timeout_s * 1e9);
  take_slam_reports();
  while (reports_taken_ < handed_to_slam_ && steady_ns() < deadline && !from_slam_.run_stopped()) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    take_slam_reports();
  }
}

// SLAM's constant-velocity prediction as the divergence engine takes it (no hint before two
// tracked poses).
MotionHint GateStage::predicted_motion(double t_ref_s, double t_cur_s) const {
  MotionHint hint;
  if (const auto T = motion_.predict(t_ref_s, t_cur_s)) hint.T_ref_cur = *T;
  return hint;
}

std::span<const std::optional<double>> GateStage::budget_values(const Divergence& dv) {
  const auto& ms = options_.budget_measures;
  for (std::size_t i = 0; i < ms.size(); ++i) budget_values_[i] = dv.value(ms[i]);
  return {budget_values_.data(), ms.size()};
}

// The switcher sees the divergence of each kept frame (after the first) against the frame kept
// before it (or, with DivergenceStride::kConsecutive, the input frame before it): the quantity
// the profiles' bounds were measured in (RuntimeOptions::switcher_stride).
void GateStage::update_switcher(const Frame& frame, const policies::Divergence& div) {
  const policies::SwitchDecision sd = switcher_->update(frame.t_s, div);
  for (int i = 0; i < sd.event_count; ++i) {
    report_switch_event(sd.events[static_cast<std::size_t>(i)], frame.index);
  }
  if (sd.out_of_envelope != out_of_envelope_) {
    AdaptationEvent e;
    e.kind = sd.out_of_envelope ? EventKind::kOutOfEnvelope : EventKind::kBackInEnvelope;
    e.t_s = frame.t_s;
    e.frame_index = frame.index;
    e.from_profile = profiles_.names[sd.active];
    e.delta_I = sd.statistic.intensity;
    e.delta_D = sd.statistic.depth;
    e.reason = sd.out_of_envelope ? "no eligible profile's bound covers the divergence"
                                  : "a profile's bound covers the divergence again";
    out_of_envelope_ = sd.out_of_envelope;
    sink_.post_event(std::move(e));
  }
  active_.store(static_cast<std::uint32_t>(sd.active));
  if (sd.switched) publish_state(true);
}

// The active profile's budget (the keep fraction it was measured at) from the frame after the
// switch on; profiles without one run at the options' budget.
void GateStage::hold_profile_budget() {
  const std::size_t active = active_.load();
  if (active == budget_profile_) return;
  budget_profile_ = active;
  const std::optional<double>& own = profiles_.profiles[active].keep_fraction;
  (void)gate_.set_keep_fraction(own ? *own : options_.gate.budget.keep_fraction);
}

}  // namespace slamadapt::runtime::detail
