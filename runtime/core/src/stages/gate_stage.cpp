#include "gate_stage.hpp"

#include <cmath>
#include <chrono>
#include <cstdio>
#include <thread>

namespace slamadapt::runtime::detail {
namespace {

DecisionReason to_decision_reason(policies::GateReason r) {
  switch (r) {
    case policies::GateReason::kFirstFrame: return DecisionReason::kFirstFrame;
    case policies::GateReason::kPaused: return DecisionReason::kGatingPaused;
    case policies::GateReason::kIntensity: return DecisionReason::kIntensityDivergence;
    case policies::GateReason::kDepth: return DecisionReason::kDepthDivergence;
    case policies::GateReason::kGap: return DecisionReason::kMaxGap;
    case policies::GateReason::kBelowThreshold: return DecisionReason::kBelowThreshold;
    case policies::GateReason::kEveryFrame: return DecisionReason::kEveryFrame;
    case policies::GateReason::kFixedRateKeep: return DecisionReason::kFixedRateKeep;
    case policies::GateReason::kFixedRate: return DecisionReason::kFixedRate;
    case policies::GateReason::kMotion: return DecisionReason::kMotion;
    case policies::GateReason::kTrackingGuard: return DecisionReason::kTrackingGuard;
    case policies::GateReason::kBudgetThrottle: return DecisionReason::kBudgetThrottle;
  }
  return DecisionReason::kBelowThreshold;
}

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
                     BatteryReader& battery, FramePool& pool, EventSink& sink, SlamStage& slam)
    : options_(options),
      profiles_(profiles),
      battery_(battery),
      pool_(pool),
      sink_(sink),
      slam_(slam),
      input_(options.input_queue_capacity),
      input_drops_(256),
      commands_(64),
      engine_(engine_options(options)),
      gate_(options.gate),
      stamps_(options.max_stamp_step_s),
      gate_work_hist_(std::make_unique<LatencyHistogram>()),
      gate_cpu_hist_(std::make_unique<LatencyHistogram>()),
      decision_hist_(std::make_unique<LatencyHistogram>()) {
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
  measure_scale_.fill(kNotComputed);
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
  thread_ = std::thread([this] { gate_loop(); });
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
  s.slam_stalled = slam_.stalled();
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
  if (slam_.take_energy(energy_j, t_s)) {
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
  SlamStage::TrackingReport r;
  while (slam_.take_report(r)) {
    ++reports_taken_;
    gate_.report_tracking(r.quality);
    last_tracking_ = r.quality;
    if (!r.good) continue;
    T_prev_good_ = T_last_good_;
    t_prev_good_ = t_last_good_;
    T_last_good_ = r.T_world_cam;
    t_last_good_ = r.t_s;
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
  while (reports_taken_ < handed_to_slam_ && steady_ns() < deadline && !slam_.run_stopped()) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    take_slam_reports();
  }
}

// Constant velocity from SLAM's last two good poses, D = T_prev^-1 T_last over their time step,
// scaled to the time since the reference: T_ref_cur = D^s, s = (t_cur - t_ref) / (t_last - t_prev)
// (angle and translation scaled alike). No hint before two poses, or for an implausible s.
MotionHint GateStage::predicted_motion(double t_ref_s, double t_cur_s) const {
  MotionHint hint;
  const double dt = t_last_good_ - t_prev_good_;
  if (!(dt > 0.0) || !std::isfinite(dt)) return hint;
  const double s = (t_cur_s - t_ref_s) / dt;
  if (!(s >= 0.0 && s <= 100.0)) return hint;
  const Eigen::Isometry3d D = T_prev_good_.inverse() * T_last_good_;
  const Eigen::AngleAxisd aa(D.rotation());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(aa.angle() * s, aa.axis()).toRotationMatrix();
  T.translation() = D.translation() * s;
  hint.T_ref_cur = T;
  return hint;
}

// One measure: its value in its own units. Several: each divided by its typical value at a keep,
// the largest ratio (NaN until every measure has a scale: the budget then throttles).
double GateStage::budget_measure(const Divergence& dv) const {
  const auto& ms = options_.budget_measures;
  if (ms.size() == 1) return dv.value(ms.front()).value_or(kNotComputed);
  double combined = kNotComputed;
  for (const Measure m : ms) {
    const auto v = dv.value(m);
    const double scale = measure_scale_[static_cast<std::size_t>(m)];
    if (!v || !(scale > 0.0)) continue;
    const double r = *v / scale;
    if (!(combined >= r)) combined = r;
  }
  return combined;
}

void GateStage::learn_measure_scales(const Divergence& dv) {
  constexpr double kRate = 0.1;  // ~ the last 10 keeps
  for (const Measure m : options_.budget_measures) {
    const auto v = dv.value(m);
    if (!v || !(*v > 0.0) || !std::isfinite(*v)) continue;
    double& scale = measure_scale_[static_cast<std::size_t>(m)];
    scale = std::isnan(scale) ? *v : (1.0 - kRate) * scale + kRate * *v;
  }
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

void GateStage::gate_frame(const InputEntry& entry) {
  const std::int64_t t0 = steady_ns();
  const double cpu0_ms = thread_cpu_ms();
  const Frame& frame = pool_[entry.slot];
  if (!screen_stamp(entry, frame)) return;
  if (!have_first_t_) {
    first_t_s_ = frame.t_s;
    have_first_t_ = true;
  }
  last_t_s_ = frame.t_s;
  if (slam_.take_reset_request()) {
    gate_.reset();
    ref_ = -1;
  }

  Notice n;
  n.kind = Notice::Kind::kDecision;
  FrameDecision& d = n.decision;
  d.t_s = frame.t_s;
  d.index = frame.index;
  d.sequence = entry.sequence;

  int cur = 0;
  while (cur == ref_ || cur == prev_) ++cur;
  FrameSignature& sig = signatures_[cur];
  const DivergenceStatus status = engine_.compute_signature(frame, sig);
  std::int64_t waited_ns = 0;  // waiting for SLAM is not the gate's work
  if (budget_mode_ && options_.block_when_full) {
    const std::int64_t w0 = steady_ns();
    wait_for_slam_reports();
    waited_ns = steady_ns() - w0;
  } else {
    take_slam_reports();
  }
  read_battery(frame.t_s);
  d.battery_soc = last_soc_;

  RunCounters& counters = sink_.counters();
  bool keep = false;
  if (status != DivergenceStatus::kOk) {
    d.reason = DecisionReason::kInvalidFrame;
    counters.dropped_invalid.fetch_add(1);
  } else {
    policies::Divergence div{kNotComputed, kNotComputed};
    double measure = kNotComputed;
    Divergence dv;
    if (ref_ >= 0) {
      const FrameSignature& ref = signatures_[ref_];
      dv = budget_mode_ ? engine_.divergence(sig, ref, predicted_motion(ref.t_s(), frame.t_s),
                                             ref_measures_)
                        : engine_.divergence(sig, ref);
      if (dv.ok()) {
        if (budget_mode_ && !path_rule_) measure = budget_measure(dv);
        div.intensity = dv.value(options_.intensity_measure).value_or(kNotComputed);
        div.depth = dv.depth_valid ? dv.depth : kNotComputed;
      } else {
        // A size change (or a new layout): no comparable reference; start over.
        gate_.reset();
        ref_ = -1;
      }
    }
    policies::Divergence consecutive{kNotComputed, kNotComputed};
    if (prev_ >= 0) {
      const FrameSignature& prev = signatures_[prev_];
      const Divergence dc = engine_.divergence(
          sig, prev, path_rule_ ? predicted_motion(prev.t_s(), frame.t_s) : MotionHint{},
          prev_measures_);
      if (dc.ok()) {
        d.delta_I_consecutive = dc.value(options_.intensity_measure).value_or(kNotComputed);
        d.delta_D_consecutive = dc.depth_valid ? dc.depth : kNotComputed;
        if (path_rule_) {
          // The step from the frame before; the budget adds the steps up (BudgetRule::kPath).
          learn_measure_scales(dc);
          measure = budget_measure(dc);
        }
        consecutive = {d.delta_I_consecutive, d.delta_D_consecutive};
      }
    }
    d.delta_I = div.intensity;
    d.delta_D = div.depth;

    policies::GateInput in;
    in.t_s = frame.t_s;
    in.sequence = entry.sequence;
    in.divergence = div;
    in.measure = measure;
    in.state_of_charge = last_soc_;
    // Offline playback (block_when_full) waits for SLAM, so a full queue is no pressure there: the
    // budget gate would otherwise halve its budget on every offline run.
    in.backlog = (budget_mode_ && options_.block_when_full) ? 0.0 : slam_.backlog();
    in.active_bound = profiles_.profiles[active_.load()].ms_bound;
    if (budget_mode_ && options_.profile_keep_fractions) hold_profile_budget();
    const policies::GateDecision gd = gate_.decide(in);
    last_tau_ = gd.thresholds;
    d.tau_I = gd.thresholds.intensity;
    d.tau_D = gd.thresholds.depth;
    d.gate_measure = path_rule_ ? gd.budget_level : measure;
    d.gate_tau = gd.budget_tau;
    d.keep_fraction = gd.budget_keep_fraction;
    keep = gd.keep;
    d.reason = to_decision_reason(gd.reason);

    if (keep) {
      const bool had_reference = ref_ >= 0;
      ref_ = cur;  // the kept frame's signature is the new reference; never recomputed
      if (budget_mode_ && !path_rule_ && dv.ok()) learn_measure_scales(dv);
      if (options_.switching && had_reference) {
        update_switcher(frame, options_.switcher_stride == policies::DivergenceStride::kKept
                                   ? div
                                   : consecutive);
      }
    } else if (d.reason == DecisionReason::kFixedRate) {
      counters.dropped_fixed.fetch_add(1);
    } else {
      counters.dropped_below.fetch_add(1);
    }
  }
  prev_ = cur;

  d.kept = keep;
  d.active_profile = profiles_.names[active_.load()];
  if (options_.switching) {
    const policies::Divergence s = switcher_->statistic();
    d.switch_stat_I = s.intensity;
    d.switch_stat_D = s.depth;
  }
  d.bound_I = profiles_.profiles[active_.load()].ms_bound.intensity;
  d.bound_D = profiles_.profiles[active_.load()].ms_bound.depth;
  const std::int64_t t1 = steady_ns();
  d.gate_work_ms = ms_between(t0, t1 - waited_ns);
  d.decision_latency_ms = ms_between(entry.arrival_ns, t1);
  d.wall_ns = wall_ns();
  gate_work_hist_->add(d.gate_work_ms);
  gate_cpu_hist_->add(thread_cpu_ms() - cpu0_ms);
  decision_hist_->add(d.decision_latency_ms);
  sink_.post_notice(std::move(n));

  if (!keep) {
    pool_.release(entry.slot);
    return;
  }
  counters.kept.fetch_add(1);
  ++handed_to_slam_;
  slam_.enqueue(SlamEntry{entry.slot, entry.sequence, entry.arrival_ns, active_.load(), frame.t_s,
                          frame.index});
}

}  // namespace slamadapt::runtime::detail
