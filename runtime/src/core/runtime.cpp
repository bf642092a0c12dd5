// The runtime's threads: gate, SLAM, watchdog, notifier. See runtime.hpp for the data flow and the
// full policies; this file keeps the invariants next to the code that maintains them.
#include "slamadapt/runtime/runtime.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "latency_histogram.hpp"
#include "slamadapt/runtime/battery_reader.hpp"
#include "slamadapt/runtime/queue.hpp"
#include "slamadapt/slam/params.hpp"

namespace slamadapt::runtime {

namespace {

using Clock = std::chrono::steady_clock;

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}
std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
double ms_between(std::int64_t from_ns, std::int64_t to_ns) {
  return static_cast<double>(to_ns - from_ns) * 1e-6;
}

std::string format(const char* fmt, double a, double b, double c, double d) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

policies::SwitchCost to_switch_cost(slam::ApplyMode m) {
  switch (m) {
    case slam::ApplyMode::kLive: return policies::SwitchCost::kLive;
    case slam::ApplyMode::kResample: return policies::SwitchCost::kResample;
    case slam::ApplyMode::kReinit: return policies::SwitchCost::kReinit;
  }
  return policies::SwitchCost::kReinit;
}

DecisionReason to_decision_reason(policies::GateReason r) {
  switch (r) {
    case policies::GateReason::kFirstFrame: return DecisionReason::kFirstFrame;
    case policies::GateReason::kPaused: return DecisionReason::kGatingPaused;
    case policies::GateReason::kIntensity: return DecisionReason::kIntensityDivergence;
    case policies::GateReason::kDepth: return DecisionReason::kDepthDivergence;
    case policies::GateReason::kGap: return DecisionReason::kMaxGap;
    case policies::GateReason::kBelowThreshold: return DecisionReason::kBelowThreshold;
  }
  return DecisionReason::kBelowThreshold;
}

PoseStatus to_pose_status(slam::TrackingStatus s) {
  switch (s) {
    case slam::TrackingStatus::kOk: return PoseStatus::kOk;
    case slam::TrackingStatus::kDegraded: return PoseStatus::kDegraded;
    case slam::TrackingStatus::kLost: return PoseStatus::kLost;
  }
  return PoseStatus::kLost;
}

/// Bounds the switcher accepts (finite); an unbounded profile gets a bound no divergence reaches.
constexpr double kUnboundedMs = 1e9;
policies::MsBound finite_bound(const policies::MsBound& b) {
  return {std::isfinite(b.intensity) ? b.intensity : kUnboundedMs,
          std::isfinite(b.depth) ? b.depth : kUnboundedMs};
}

/// A battery that always reads full, for embedding code that passes none.
class FullBattery final : public BatteryReader {
 public:
  BatteryReading read(double /*t_s*/) override { return {1.0, BatteryStatus::kOk, ""}; }
  std::string describe() const override { return "none (treated as full)"; }
};

struct InputEntry {
  std::uint32_t slot = 0;
  std::uint64_t sequence = 0;
  std::int64_t arrival_ns = 0;
};

/// A frame dropped before the gate saw it (input queue full); the gate thread reports it.
struct DropNote {
  std::uint64_t sequence = 0;
  double t_s = 0.0;
  std::int64_t index = -1;
  std::int64_t arrival_ns = 0;
};

struct SlamEntry {
  std::uint32_t slot = 0;
  std::uint64_t sequence = 0;
  std::int64_t arrival_ns = 0;
  std::uint32_t profile = 0;  ///< the profile the gate wants this frame processed with
  double t_s = 0.0;
  std::int64_t index = -1;
};

/// A frame notice for observers. Trivially movable: moving one never allocates.
struct Notice {
  enum class Kind : std::uint8_t { kDecision, kPose } kind = Kind::kDecision;
  FrameDecision decision;
  FramePose pose;
};

}  // namespace

std::string_view to_string(StopReason r) {
  switch (r) {
    case StopReason::kRequested: return "requested";
    case StopReason::kSourceEnded: return "source_ended";
    case StopReason::kSourceFailed: return "source_failed";
    case StopReason::kSlamFault: return "slam_fault";
  }
  return "unknown";
}

void RuntimeOptions::validate() const {
  std::ostringstream problems;
  auto rule = [&](bool ok, const char* what) {
    if (!ok) problems << "RuntimeOptions." << what << "\n";
  };
  rule(input_queue_capacity >= 1 && input_queue_capacity <= 1024,
       "input_queue_capacity: must be in [1, 1024]");
  rule(slam_queue_capacity >= 1 && slam_queue_capacity <= 1024,
       "slam_queue_capacity: must be in [1, 1024]");
  rule(fixed_rate_keep_every >= 1, "fixed_rate_keep_every: must be >= 1");
  rule(slam_watchdog_timeout_s > 0.0 && std::isfinite(slam_watchdog_timeout_s),
       "slam_watchdog_timeout_s: must be > 0 and finite");
  rule(max_pipeline_restarts >= 0, "max_pipeline_restarts: must be >= 0");
  rule(state_period_s > 0.0, "state_period_s: must be > 0");
  rule(notice_queue_capacity >= 16, "notice_queue_capacity: must be >= 16");
  rule(divergence.measures.has(intensity_measure),
       "intensity_measure: must be one of divergence.measures");
  rule(intensity_measure != Measure::kDepthKl, "intensity_measure: must be an intensity measure");
  if (const std::string g = gate.validate(); !g.empty()) problems << g << "\n";
  if (const std::string s = switcher.validate(); !s.empty()) problems << s << "\n";
  if (const std::string t = targets.validate(); !t.empty()) problems << t << "\n";
  if (const std::string e = energy_model.validate(); !e.empty()) problems << e << "\n";
  try {
    divergence.validate();
  } catch (const std::exception& e) {
    problems << e.what() << "\n";
  }
  std::string text = problems.str();
  if (!text.empty()) {
    text.pop_back();
    throw std::invalid_argument(text);
  }
}

class Runtime::Impl {
 public:
  Impl(RuntimeOptions opts, std::unique_ptr<slam::Pipeline> pipe,
       std::vector<RuntimeProfile> profs, std::unique_ptr<BatteryReader> bat)
      : options_(std::move(opts)),
        pipeline_(std::move(pipe)),
        battery_(bat ? std::move(bat) : std::make_unique<FullBattery>()),
        engine_((options_.validate(), options_.divergence)),
        gate_(options_.gate),
        free_slots_(options_.input_queue_capacity + options_.slam_queue_capacity + 3),
        input_q_(options_.input_queue_capacity),
        input_drops_(256),
        slam_q_(options_.slam_queue_capacity),
        commands_(64),
        notices_(options_.notice_queue_capacity),
        events_(1024),
        gate_work_hist_(std::make_unique<detail::LatencyHistogram>()),
        decision_hist_(std::make_unique<detail::LatencyHistogram>()),
        slam_hist_(std::make_unique<detail::LatencyHistogram>()),
        pose_hist_(std::make_unique<detail::LatencyHistogram>()) {
    if (!pipeline_) throw std::invalid_argument("Runtime: no pipeline given");
    descriptions_ = pipeline_->describe_params();
    const slam::ParamSet defaults = slam::default_params(descriptions_);
    if (profs.empty()) {
      RuntimeProfile p;
      p.name = "default";
      profs.push_back(std::move(p));
      default_profile_ = true;
    }
    for (auto& p : profs) {
      if (p.name.empty()) throw std::invalid_argument("Runtime: a profile has an empty name");
      if (std::find(names_.begin(), names_.end(), p.name) != names_.end()) {
        throw std::invalid_argument("Runtime: two profiles are named '" + p.name + "'");
      }
      // Each profile's full parameter set: a switch applies all of it, so parameters a profile
      // does not name return to the pipeline's defaults instead of keeping the previous profile's.
      p.params = slam::merge_params(descriptions_, defaults, p.params,
                                    "profile '" + p.name + "' for " + pipeline_->name());
      names_.push_back(p.name);
    }
    profiles_ = std::move(profs);

    std::vector<policies::ProfilePoint> points;
    for (const auto& p : profiles_) {
      points.push_back({p.name, finite_bound(p.ms_bound), p.metrics});
    }
    std::optional<std::size_t> initial;
    if (!options_.initial_profile.empty()) {
      const auto it = std::find(names_.begin(), names_.end(), options_.initial_profile);
      if (it == names_.end()) {
        throw std::invalid_argument("RuntimeOptions.initial_profile: no profile named '" +
                                    options_.initial_profile + "'");
      }
      initial = static_cast<std::size_t>(it - names_.begin());
    }
    switcher_ = std::make_unique<policies::ProfileSwitcher>(std::move(points), options_.targets,
                                                            options_.switcher, initial);
    const std::size_t n = profiles_.size();
    std::vector<policies::SwitchCost> costs(n * n, policies::SwitchCost::kLive);
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = 0; b < n; ++b) {
        slam::ApplyMode worst = slam::ApplyMode::kLive;
        for (const auto& d : descriptions_) {
          const auto ia = profiles_[a].params.find(d.name);
          const auto ib = profiles_[b].params.find(d.name);
          if (ia != profiles_[a].params.end() && ib != profiles_[b].params.end() &&
              !(ia->second == ib->second)) {
            worst = std::max(worst, d.apply);
          }
        }
        costs[a * n + b] = to_switch_cost(worst);
      }
    }
    switcher_->set_switch_costs(std::move(costs));
    active_.store(static_cast<std::uint32_t>(switcher_->active()));
    frames_per_profile_.assign(n, 0);

    const std::size_t pool = free_slots_.capacity();
    frames_.resize(pool);
    for (std::uint32_t i = 0; i < pool; ++i) (void)free_slots_.try_push(std::uint32_t(i));
  }

  ~Impl() {
    if (started_ && !stopped_) stop(StopReason::kRequested, {});
  }

  // ----------------------------------------------------------------------------------------
  // Public operations

  void add_observer(std::shared_ptr<RuntimeObserver> o) {
    if (started_) throw std::logic_error("Runtime::add_observer: call it before start()");
    if (o) observers_.push_back(std::move(o));
  }
  void add_command_inbox(std::shared_ptr<CommandInbox> inbox) {
    if (started_) throw std::logic_error("Runtime::add_command_inbox: call it before start()");
    if (inbox) inboxes_.push_back(std::move(inbox));
  }

  void start() {
    if (started_.exchange(true)) throw std::logic_error("Runtime::start: already started");
    start_wall_ns_ = steady_ns();
    last_state_ns_ = start_wall_ns_;
    {
      AdaptationEvent e;
      e.kind = EventKind::kStarted;
      e.from_profile = names_[active_.load()];
      std::ostringstream why;
      why << "pipeline " << pipeline_->name() << "; " << profiles_.size() << " profile(s):";
      for (const auto& n : names_) why << ' ' << n;
      if (default_profile_) why << " (no profile given: the pipeline's default parameters)";
      why << "; battery " << battery_->describe() << "; gate "
          << (options_.gate_mode == GateMode::kDivergence   ? "divergence"
              : options_.gate_mode == GateMode::kEveryFrame ? "every_frame"
                                                            : "fixed_rate")
          << "; switching " << (options_.switching ? "on" : "off");
      e.reason = why.str();
      emit_event(std::move(e));
    }
    publish_state(true);
    notifier_thread_ = std::thread([this] { notifier_loop(); });
    watchdog_thread_ = std::thread([this] { watchdog_loop(); });
    slam_thread_ = std::thread([this] { slam_loop(); });
    gate_thread_ = std::thread([this] { gate_loop(); });
  }

  PushResult push(Frame&& frame) {
    if (!started_ || stopping_.load(std::memory_order_acquire)) return PushResult::kRefused;
    const std::int64_t arrival = steady_ns();
    std::uint32_t slot = 0;
    if (free_slots_.try_pop(slot) != PopStatus::kValue) {
      // Only possible with several producers pushing at once: every slot is in flight.
      const std::uint64_t seq = next_sequence_.fetch_add(1);
      frames_in_.fetch_add(1);
      dropped_input_.fetch_add(1);
      (void)input_drops_.try_push(DropNote{seq, frame.t_s, frame.index, arrival});
      return PushResult::kDropped;
    }
    std::swap(frames_[slot], frame);
    const std::uint64_t seq = next_sequence_.fetch_add(1);
    InputEntry entry{slot, seq, arrival};
    if (options_.block_when_full) {
      if (input_q_.push_wait(std::move(entry)) == PushStatus::kClosed) {
        std::swap(frames_[slot], frame);
        release(slot);
        return PushResult::kRefused;
      }
      frames_in_.fetch_add(1);
      return PushResult::kQueued;
    }
    InputEntry dropped;
    const PushStatus st = input_q_.push_drop_oldest(std::move(entry), dropped);
    if (st == PushStatus::kClosed) {
      std::swap(frames_[slot], frame);
      release(slot);
      return PushResult::kRefused;
    }
    frames_in_.fetch_add(1);
    if (st == PushStatus::kDroppedOldest) {
      const Frame& old = frames_[dropped.slot];
      dropped_input_.fetch_add(1);
      (void)input_drops_.try_push(
          DropNote{dropped.sequence, old.t_s, old.index, dropped.arrival_ns});
      release(dropped.slot);
      return PushResult::kQueuedDroppedOldest;
    }
    return PushResult::kQueued;
  }

  CommandResult submit(const Command& c) {
    CommandResult r = check_command(c);
    if (r && !started_) r = {false, "the runtime is not running"};
    if (r && !commands_.try_push(Command(c))) {
      r = {false, "command queue full (64 pending); try again"};
    }
    if (!r) emit_command_answer(c, r, kNotComputed);  // not the gate thread: no frame time
    return r;
  }

  RunSummary stop(StopReason reason, std::string detail) {
    std::lock_guard lock(stop_mutex_);
    if (stopped_) return summary_;
    stopped_ = true;
    if (!started_) {
      summary_.stop_reason = reason;
      summary_.stop_detail = std::move(detail);
      summary_.battery = battery_->describe();
      summary_.final_profile = names_[active_.load()];
      return summary_;
    }
    stopping_.store(true, std::memory_order_release);
    input_q_.close();
    gate_thread_.join();  // drains the input queue, then closes the SLAM queue
    slam_thread_.join();  // drains the SLAM queue
    {
      std::lock_guard wl(watchdog_mutex_);
      watchdog_stop_ = true;
    }
    watchdog_cv_.notify_all();
    watchdog_thread_.join();

    absorb_energy();
    if (std::isfinite(last_t_s_)) last_soc_ = battery_->read(last_t_s_).state_of_charge;
    if (self_stop_) {
      std::lock_guard sl(self_stop_mutex_);
      reason = StopReason::kSlamFault;
      detail = self_stop_detail_;
    }
    running_ = false;
    publish_state(true);
    {
      AdaptationEvent e;
      e.kind = EventKind::kStopped;
      e.t_s = last_t_s_;
      e.from_profile = names_[active_.load()];
      e.reason = std::string(to_string(reason)) + (detail.empty() ? "" : ": " + detail);
      emit_event(std::move(e));
    }
    events_.close();
    notices_.close();
    notifier_thread_.join();

    RunSummary& s = summary_;
    s.stop_reason = reason;
    s.stop_detail = std::move(detail);
    s.counters = counters();
    s.pipeline_restarts = restarts_;
    s.notices_dropped = notices_.dropped();
    s.frames_per_profile = frames_per_profile_;
    s.final_profile = names_[active_.load()];
    s.stream_duration_s = have_first_t_ ? last_t_s_ - first_t_s_ : 0.0;
    s.wall_duration_s = ms_between(start_wall_ns_, steady_ns()) * 1e-3;
    s.slam_ms = slam_hist_->stats();
    s.gate_work_ms = gate_work_hist_->stats();
    s.decision_latency_ms = decision_hist_->stats();
    s.pose_latency_ms = pose_hist_->stats();
    s.energy_used_j = battery_->energy_used_j();
    s.frame_energy_j = frame_energy_total_;
    s.final_state_of_charge = last_soc_;
    s.battery = battery_->describe();
    return s;
  }

  RunSummary run_source(FrameSource& source, const std::atomic<bool>* interrupt) {
    if (!started_) start();
    Frame frame;
    StopReason reason = StopReason::kRequested;
    std::string detail = "interrupted";
    try {
      for (;;) {
        if (interrupt != nullptr && interrupt->load()) break;
        if (stopping()) {
          detail.clear();
          break;
        }
        const PullResult r = source.next(frame);
        if (r.status == PullStatus::kFrame) {
          last_pushed_t_ = frame.t_s;
          (void)push(std::move(frame));
        } else if (r.status == PullStatus::kSkipped) {
          source_skipped_.fetch_add(1);
        } else if (r.status == PullStatus::kEnd) {
          reason = StopReason::kSourceEnded;
          detail = source.info().uri;
          break;
        } else {
          reason = StopReason::kSourceFailed;
          detail = r.reason;
          break;
        }
      }
    } catch (const std::exception& e) {
      reason = StopReason::kSourceFailed;
      detail = std::string("source threw: ") + e.what();
    }
    if (reason == StopReason::kSourceEnded || reason == StopReason::kSourceFailed) {
      AdaptationEvent e;
      e.kind = reason == StopReason::kSourceEnded ? EventKind::kSourceEnded
                                                  : EventKind::kSourceFailed;
      e.t_s = last_pushed_t_;
      e.reason = detail;
      emit_event(std::move(e));
    }
    return stop(reason, std::move(detail));
  }

  bool stopping() const { return stopping_.load() || self_stop_.load(); }

  RuntimeState state() const {
    std::lock_guard lock(state_mutex_);
    return state_;
  }

  const std::vector<RuntimeProfile>& profiles() const { return profiles_; }
  const RuntimeOptions& options() const { return options_; }
  bool using_default_profile() const { return default_profile_; }

 private:
  // ----------------------------------------------------------------------------------------
  // Shared helpers (any thread)

  void release(std::uint32_t slot) {
    const bool ok = free_slots_.try_push(std::uint32_t(slot));
    assert(ok && "frame pool free list can hold every slot");
    (void)ok;
  }

  FrameCounters counters() const {
    FrameCounters c;
    c.frames_in = frames_in_.load();
    c.kept_by_gate = kept_.load();
    c.processed = processed_.load();
    c.dropped_below_threshold = dropped_below_.load();
    c.dropped_input_queue_full = dropped_input_.load();
    c.dropped_slam_queue_full = dropped_slam_.load();
    c.dropped_invalid = dropped_invalid_.load();
    c.dropped_fixed_rate = dropped_fixed_.load();
    c.dropped_runtime_stopped = dropped_stopped_.load();
    c.source_skipped = source_skipped_.load();
    c.slam_failures = slam_failures_.load();
    c.tracking_lost = tracking_lost_.load();
    c.profile_switches = switches_.load();
    return c;
  }

  void emit_event(AdaptationEvent&& e) {
    std::lock_guard lock(event_mutex_);
    e.sequence = event_sequence_++;
    e.wall_ns = wall_ns();
    (void)events_.push_wait(std::move(e));
  }

  void emit_notice(Notice&& n) {
    if (options_.block_when_full) {
      (void)notices_.push_wait(std::move(n));
    } else {
      Notice dropped;
      (void)notices_.push_drop_oldest(std::move(n), dropped);
    }
  }

  CommandResult check_command(const Command& c) const {
    if (!options_.accept_commands) return {false, "commands are disabled by configuration"};
    return validate(c, names_);
  }

  void emit_command_answer(const Command& c, const CommandResult& r, double t_s) {
    AdaptationEvent e;
    e.kind = r.accepted ? EventKind::kCommandAccepted : EventKind::kCommandRejected;
    e.t_s = t_s;
    e.from_profile = names_[active_.load()];
    e.reason = r.accepted ? std::string(to_string(c.kind)) : r.reason;
    e.command = c.kind;
    e.command_id = c.id;
    e.command_origin = c.origin;
    if (c.kind == CommandKind::kForceProfile) e.to_profile = c.profile;
    emit_event(std::move(e));
  }

  /// Called by the gate thread; snapshots everything into the state and hands it to observers.
  void publish_state(bool force) {
    const std::int64_t now = steady_ns();
    if (!force && ms_between(last_state_ns_, now) < options_.state_period_s * 1e3) return;
    last_state_ns_ = now;
    RuntimeState s;
    s.t_s = last_t_s_;
    s.wall_ns = wall_ns();
    s.active_profile = names_[active_.load()];
    if (switcher_->forced()) s.forced_profile = names_[switcher_->active()];
    s.tau_I = last_tau_.intensity;
    s.tau_D = last_tau_.depth;
    s.battery_soc = last_soc_;
    s.battery_fallback = battery_fallback_;
    const double known = battery_->energy_used_j();
    s.energy_used_j = std::isnan(known) ? frame_energy_total_ : known;
    s.ate_target_m = switcher_->targets().max_ate_m;
    s.counters = counters();
    s.input_queue_depth = static_cast<std::uint32_t>(input_q_.size());
    s.input_queue_capacity = static_cast<std::uint32_t>(input_q_.capacity());
    s.slam_queue_depth = static_cast<std::uint32_t>(slam_q_.size());
    s.slam_queue_capacity = static_cast<std::uint32_t>(slam_q_.capacity());
    s.out_of_envelope = out_of_envelope_;
    s.paused = gate_.paused();
    s.running = running_;
    s.slam_stalled = slam_stalled_.load();
    std::lock_guard lock(state_mutex_);
    state_ = s;
    state_pending_ = true;
  }

  // ----------------------------------------------------------------------------------------
  // Gate thread

  void gate_loop() {
    for (;;) {
      InputEntry entry;
      const PopStatus st = input_q_.pop(entry, std::chrono::milliseconds(20));
      report_input_drops();
      take_commands();
      if (st == PopStatus::kClosed) break;
      if (st == PopStatus::kValue) gate_frame(entry);
      publish_state(false);
    }
    report_input_drops();
    slam_q_.close();
  }

  void report_input_drops() {
    DropNote note;
    while (input_drops_.try_pop(note) == PopStatus::kValue) {
      Notice n;
      n.kind = Notice::Kind::kDecision;
      FrameDecision& d = n.decision;
      d.t_s = note.t_s;
      d.index = note.index;
      d.sequence = note.sequence;
      d.kept = false;
      d.reason = DecisionReason::kInputQueueFull;
      d.active_profile = names_[active_.load()];
      d.battery_soc = last_soc_;
      d.decision_latency_ms = ms_between(note.arrival_ns, steady_ns());
      d.wall_ns = wall_ns();
      emit_notice(std::move(n));
    }
  }

  void take_commands() {
    Command c;
    while (commands_.try_pop(c) == PopStatus::kValue) apply_command(c);
    for (auto& inbox : inboxes_) {
      while (inbox->pop(c)) {
        const CommandResult r = check_command(c);
        if (!r) {
          emit_command_answer(c, r, last_t_s_);
          continue;
        }
        apply_command(c);
      }
    }
  }

  void apply_command(const Command& c) {
    emit_command_answer(c, {true, {}}, last_t_s_);
    switch (c.kind) {
      case CommandKind::kForceProfile: {
        const auto index = switcher_->find(c.profile);
        if (!index) break;  // validated before; profiles never change during a run
        const policies::SwitchEvent ev = switcher_->force(*index, last_t_s_);
        report_switch_event(ev, -1);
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

  void report_switch_event(const policies::SwitchEvent& ev, std::int64_t frame_index) {
    AdaptationEvent e;
    e.t_s = ev.t_s;
    e.frame_index = frame_index;
    e.from_profile = names_[ev.from];
    e.to_profile = names_[ev.to];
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
      switches_.fetch_add(1);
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
    emit_event(std::move(e));
  }

  /// Charges the battery with the energy of the frames SLAM processed since the last call. Gate
  /// thread (or stop(), after the gate thread ended).
  void absorb_energy() {
    std::lock_guard lock(energy_mutex_);
    if (energy_pending_frames_ > 0) {
      battery_->on_frame_processed(energy_pending_t_s_, energy_pending_j_);
      frame_energy_total_ += energy_pending_j_;
      energy_pending_j_ = 0.0;
      energy_pending_frames_ = 0;
    }
  }

  void read_battery(double t_s) {
    absorb_energy();
    const BatteryReading r = battery_->read(t_s);
    last_soc_ = r.state_of_charge;
    const bool fallback = r.status == BatteryStatus::kFallback;
    if (fallback != battery_fallback_) {
      battery_fallback_ = fallback;
      AdaptationEvent e;
      e.kind = EventKind::kBatteryFallback;
      e.t_s = t_s;
      e.from_profile = names_[active_.load()];
      if (fallback) {
        const std::string detail = battery_->last_error();
        e.reason = std::string("battery reading failed (") + r.note + (detail.empty() ? "" : ": ") +
                   detail + "); using the conservative level " +
                   std::to_string(r.state_of_charge);
      } else {
        e.reason = "battery readings valid again";
      }
      emit_event(std::move(e));
      publish_state(true);
    }
  }

  void gate_frame(const InputEntry& entry) {
    const std::int64_t t0 = steady_ns();
    const Frame& frame = frames_[entry.slot];
    if (!have_first_t_) {
      first_t_s_ = frame.t_s;
      have_first_t_ = true;
    }
    last_t_s_ = frame.t_s;
    if (reset_gate_requested_.exchange(false)) {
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
    read_battery(frame.t_s);
    d.battery_soc = last_soc_;

    bool keep = false;
    if (status != DivergenceStatus::kOk) {
      d.reason = DecisionReason::kInvalidFrame;
      dropped_invalid_.fetch_add(1);
    } else {
      policies::Divergence div{kNotComputed, kNotComputed};
      if (ref_ >= 0) {
        const Divergence dv = engine_.divergence(sig, signatures_[ref_]);
        if (dv.ok()) {
          div.intensity = dv.value(options_.intensity_measure).value_or(kNotComputed);
          div.depth = dv.depth_valid ? dv.depth : kNotComputed;
        } else {
          // A size change (or a new layout): no comparable reference; start over.
          gate_.reset();
          ref_ = -1;
        }
      }
      if (prev_ >= 0) {
        const Divergence dc = engine_.divergence(sig, signatures_[prev_]);
        if (dc.ok()) {
          d.delta_I_consecutive = dc.value(options_.intensity_measure).value_or(kNotComputed);
          d.delta_D_consecutive = dc.depth_valid ? dc.depth : kNotComputed;
        }
      }
      d.delta_I = div.intensity;
      d.delta_D = div.depth;

      const std::uint32_t active = active_.load();
      policies::GateInput in;
      in.t_s = frame.t_s;
      in.divergence = div;
      in.state_of_charge = last_soc_;
      in.backlog = static_cast<double>(slam_q_.size()) / static_cast<double>(slam_q_.capacity());
      in.active_bound = profiles_[active].ms_bound;
      const policies::GateDecision gd = gate_.decide(in);
      last_tau_ = gd.thresholds;
      d.tau_I = gd.thresholds.intensity;
      d.tau_D = gd.thresholds.depth;

      if (gd.reason == policies::GateReason::kFirstFrame ||
          gd.reason == policies::GateReason::kPaused ||
          options_.gate_mode == GateMode::kDivergence) {
        keep = gd.keep;
        d.reason = to_decision_reason(gd.reason);
      } else if (options_.gate_mode == GateMode::kEveryFrame) {
        keep = true;
        d.reason = DecisionReason::kEveryFrame;
      } else {
        keep = entry.sequence % static_cast<std::uint64_t>(options_.fixed_rate_keep_every) == 0;
        d.reason = keep ? DecisionReason::kFixedRateKeep : DecisionReason::kFixedRate;
      }

      if (keep) {
        const bool had_reference = ref_ >= 0;
        ref_ = cur;  // the kept frame's signature is the new reference; never recomputed
        if (options_.switching && had_reference) {
          const policies::SwitchDecision sd = switcher_->update(frame.t_s, div);
          for (int i = 0; i < sd.event_count; ++i) {
            report_switch_event(sd.events[static_cast<std::size_t>(i)], frame.index);
          }
          if (sd.out_of_envelope != out_of_envelope_) {
            AdaptationEvent e;
            e.kind = sd.out_of_envelope ? EventKind::kOutOfEnvelope : EventKind::kBackInEnvelope;
            e.t_s = frame.t_s;
            e.frame_index = frame.index;
            e.from_profile = names_[sd.active];
            e.delta_I = sd.statistic.intensity;
            e.delta_D = sd.statistic.depth;
            e.reason = sd.out_of_envelope ? "no eligible profile's bound covers the divergence"
                                          : "a profile's bound covers the divergence again";
            out_of_envelope_ = sd.out_of_envelope;
            emit_event(std::move(e));
          }
          active_.store(static_cast<std::uint32_t>(sd.active));
          if (sd.switched) publish_state(true);
        }
      } else if (d.reason == DecisionReason::kFixedRate) {
        dropped_fixed_.fetch_add(1);
      } else {
        dropped_below_.fetch_add(1);
      }
    }
    prev_ = cur;

    d.kept = keep;
    d.active_profile = names_[active_.load()];
    const std::int64_t t1 = steady_ns();
    d.gate_work_ms = ms_between(t0, t1);
    d.decision_latency_ms = ms_between(entry.arrival_ns, t1);
    d.wall_ns = wall_ns();
    gate_work_hist_->add(d.gate_work_ms);
    decision_hist_->add(d.decision_latency_ms);
    emit_notice(std::move(n));

    if (!keep) {
      release(entry.slot);
      return;
    }
    kept_.fetch_add(1);
    SlamEntry se{entry.slot, entry.sequence, entry.arrival_ns, active_.load(), frame.t_s,
                 frame.index};
    PushStatus st;
    SlamEntry dropped;
    if (options_.block_when_full) {
      st = slam_q_.push_wait(std::move(se));
    } else {
      st = slam_q_.push_drop_oldest(std::move(se), dropped);
    }
    if (st == PushStatus::kClosed) {
      report_unprocessed(se, DecisionReason::kRuntimeStopped);
      release(entry.slot);
    } else if (st == PushStatus::kDroppedOldest) {
      report_unprocessed(dropped, DecisionReason::kSlamQueueFull);
      release(dropped.slot);
    }
  }

  /// A kept frame that SLAM will never process: a second decision says why. Any thread.
  void report_unprocessed(const SlamEntry& se, DecisionReason reason) {
    (reason == DecisionReason::kSlamQueueFull ? dropped_slam_ : dropped_stopped_).fetch_add(1);
    Notice n;
    n.kind = Notice::Kind::kDecision;
    n.decision.t_s = se.t_s;
    n.decision.index = se.index;
    n.decision.sequence = se.sequence;
    n.decision.kept = false;
    n.decision.reason = reason;
    n.decision.active_profile = names_[se.profile];  // battery_soc stays NaN: not this thread's
    n.decision.wall_ns = wall_ns();
    emit_notice(std::move(n));
  }

  // ----------------------------------------------------------------------------------------
  // SLAM thread

  void slam_loop() {
    SlamEntry entry;
    while (slam_q_.pop(entry) == PopStatus::kValue) {
      if (self_stop_) {
        report_unprocessed(entry, DecisionReason::kRuntimeStopped);
      } else {
        process_one(entry);
      }
      release(entry.slot);
    }
  }

  void fatal(std::string why) {
    {
      std::lock_guard lock(self_stop_mutex_);
      if (self_stop_) return;
      self_stop_detail_ = std::move(why);
    }
    self_stop_ = true;
    input_q_.close();  // push() refuses from now on; the gate drains and ends
  }

  void slam_fault(const std::string& what, const SlamEntry& entry) {
    slam_failures_.fetch_add(1);
    {
      AdaptationEvent e;
      e.kind = EventKind::kSlamFault;
      e.t_s = entry.t_s;
      e.frame_index = entry.index;
      e.from_profile = names_[current_profile_];
      e.reason = what;
      emit_event(std::move(e));
    }
    if (options_.on_slam_fault == FaultPolicy::kStop) {
      fatal(what + " (on_slam_fault = stop)");
      return;
    }
    if (restarts_ >= static_cast<std::uint64_t>(options_.max_pipeline_restarts)) {
      fatal(what + " (after " + std::to_string(restarts_) + " pipeline restarts: giving up)");
      return;
    }
    try {
      pipeline_->start(profiles_[current_profile_].params, last_good_pose_);
    } catch (const std::exception& ex) {
      fatal(what + "; restarting the pipeline failed: " + ex.what());
      return;
    }
    ++restarts_;
    reset_gate_requested_ = true;
    AdaptationEvent e;
    e.kind = EventKind::kPipelineRestarted;
    e.t_s = entry.t_s;
    e.frame_index = entry.index;
    e.from_profile = names_[current_profile_];
    e.reason = "restarted at the last good pose after: " + what;
    emit_event(std::move(e));
  }

  void process_one(const SlamEntry& entry) {
    const Frame& frame = frames_[entry.slot];
    if (!pipeline_started_) {
      last_good_pose_ = (options_.start_at_ground_truth && frame.T_world_cam_gt)
                            ? *frame.T_world_cam_gt
                            : Eigen::Isometry3d::Identity();
      current_profile_ = entry.profile;
      try {
        pipeline_->start(profiles_[current_profile_].params, last_good_pose_);
      } catch (const std::exception& ex) {
        fatal(std::string("Pipeline::start failed: ") + ex.what());
        report_unprocessed(entry, DecisionReason::kRuntimeStopped);
        return;
      }
      pipeline_started_ = true;
    } else if (entry.profile != current_profile_) {
      try {
        (void)pipeline_->apply_params(profiles_[entry.profile].params);
        current_profile_ = entry.profile;
      } catch (const std::exception& ex) {
        AdaptationEvent e;
        e.kind = EventKind::kSlamFault;
        e.t_s = entry.t_s;
        e.frame_index = entry.index;
        e.from_profile = names_[current_profile_];
        e.to_profile = names_[entry.profile];
        e.reason = std::string("apply_params failed; staying on the previous profile: ") +
                   ex.what();
        emit_event(std::move(e));
      }
    }

    std::uint64_t call = 0;
    const std::int64_t t0 = steady_ns();
    {
      std::lock_guard lock(watchdog_mutex_);
      call = ++call_id_;
      busy_call_ = call;
      busy_since_ns_ = t0;
      busy_index_ = entry.index;
    }
    slam::TrackResult result;
    std::string error;
    try {
      result = pipeline_->process(frame);
    } catch (const std::exception& ex) {
      error = std::string("Pipeline::process threw: ") + ex.what();
    } catch (...) {
      error = "Pipeline::process threw a non-standard exception";
    }
    const std::int64_t t1 = steady_ns();
    bool stalled = false;
    {
      std::lock_guard lock(watchdog_mutex_);
      busy_call_ = 0;
      stalled = stalled_call_ == call;
    }
    slam_stalled_ = false;
    processed_.fetch_add(1);
    frames_per_profile_[current_profile_] += 1;

    Notice n;
    n.kind = Notice::Kind::kPose;
    FramePose& p = n.pose;
    p.t_s = frame.t_s;
    p.index = frame.index;
    p.sequence = entry.sequence;
    p.profile = names_[current_profile_];
    p.slam_ms = ms_between(t0, t1);
    p.pose_latency_ms = ms_between(entry.arrival_ns, t1);
    if (frame.T_world_cam_gt) {
      p.has_ground_truth = true;
      p.T_world_cam_gt = *frame.T_world_cam_gt;
    }
    slam_hist_->add(p.slam_ms);
    pose_hist_->add(p.pose_latency_ms);

    const policies::ProfileMetrics& m = profiles_[current_profile_].metrics;
    const bool profile_has_cost = (m.energy_j_per_frame && std::isfinite(*m.energy_j_per_frame)) ||
                                  m.time_per_frame_ms > 0.0;
    p.energy_j = profile_has_cost
                     ? policies::frame_energy_j(options_.energy_model, m.energy_j_per_frame,
                                                m.time_per_frame_ms)
                     : p.slam_ms * 1e-3 * options_.energy_model.processing_power_w;
    {
      std::lock_guard lock(energy_mutex_);
      energy_pending_j_ += p.energy_j;
      energy_pending_t_s_ = frame.t_s;
      ++energy_pending_frames_;
    }

    if (!error.empty() || stalled) {
      p.status = PoseStatus::kFailed;
      p.T_world_cam = last_good_pose_;
      if (error.empty()) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "Pipeline::process stalled: took %.3f s (watchdog timeout %.3g s); result "
                      "discarded",
                      p.slam_ms * 1e-3, options_.slam_watchdog_timeout_s);
        error = buf;
      }
      p.wall_ns = wall_ns();
      emit_notice(std::move(n));
      slam_fault(error, entry);
      return;
    }
    p.status = to_pose_status(result.status);
    p.T_world_cam = result.T_world_cam;
    if (p.status == PoseStatus::kLost) {
      tracking_lost_.fetch_add(1);
    } else {
      last_good_pose_ = result.T_world_cam;
    }
    p.wall_ns = wall_ns();
    emit_notice(std::move(n));
  }

  // ----------------------------------------------------------------------------------------
  // Watchdog thread

  void watchdog_loop() {
    const auto timeout_ns = static_cast<std::int64_t>(options_.slam_watchdog_timeout_s * 1e9);
    const auto period = std::chrono::nanoseconds(std::clamp<std::int64_t>(
        timeout_ns / 4, 1'000'000, 50'000'000));
    std::unique_lock lock(watchdog_mutex_);
    while (!watchdog_stop_) {
      watchdog_cv_.wait_for(lock, period);
      if (watchdog_stop_) break;
      if (busy_call_ == 0 || stalled_call_ == busy_call_) continue;
      const std::int64_t running = steady_ns() - busy_since_ns_;
      if (running <= timeout_ns) continue;
      stalled_call_ = busy_call_;
      const std::int64_t index = busy_index_;
      lock.unlock();
      slam_stalled_ = true;
      AdaptationEvent e;
      e.kind = EventKind::kSlamFault;
      e.frame_index = index;
      e.from_profile = names_[active_.load()];
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "Pipeline::process on frame %" PRId64
                    " still running after %.3g s (watchdog timeout); frames are gated meanwhile",
                    index, static_cast<double>(running) * 1e-9);
      e.reason = buf;
      emit_event(std::move(e));
      lock.lock();
    }
  }

  // ----------------------------------------------------------------------------------------
  // Notifier thread

  void deliver_events() {
    AdaptationEvent e;
    while (events_.try_pop(e) == PopStatus::kValue) {
      for (auto& o : observers_) o->on_event(e);
    }
  }
  void deliver_state() {
    RuntimeState s;
    {
      std::lock_guard lock(state_mutex_);
      if (!state_pending_) return;
      state_pending_ = false;
      s = state_;
    }
    for (auto& o : observers_) o->on_state(s);
  }

  void notifier_loop() {
    for (;;) {
      Notice n;
      const PopStatus st = notices_.pop(n, std::chrono::milliseconds(10));
      deliver_events();
      if (st == PopStatus::kValue) {
        for (auto& o : observers_) {
          if (n.kind == Notice::Kind::kDecision) {
            o->on_decision(n.decision);
          } else {
            o->on_pose(n.pose);
          }
        }
      }
      deliver_state();
      if (st == PopStatus::kClosed) {
        deliver_events();
        deliver_state();
        break;  // stop() closes events before notices, so nothing can follow
      }
    }
  }

  // ----------------------------------------------------------------------------------------
  // Data

  RuntimeOptions options_;
  std::unique_ptr<slam::Pipeline> pipeline_;
  std::unique_ptr<BatteryReader> battery_;
  DivergenceEngine engine_;
  policies::FrameGate gate_;
  std::unique_ptr<policies::ProfileSwitcher> switcher_;
  std::vector<slam::ParamDescription> descriptions_;
  std::vector<RuntimeProfile> profiles_;
  std::vector<std::string> names_;
  bool default_profile_ = false;

  std::vector<Frame> frames_;  // the pool; slots circulate through the queues below
  BoundedQueue<std::uint32_t> free_slots_;
  BoundedQueue<InputEntry> input_q_;
  BoundedQueue<DropNote> input_drops_;
  BoundedQueue<SlamEntry> slam_q_;
  BoundedQueue<Command> commands_;
  BoundedQueue<Notice> notices_;
  BoundedQueue<AdaptationEvent> events_;
  std::mutex event_mutex_;
  std::uint64_t event_sequence_ = 0;

  std::vector<std::shared_ptr<RuntimeObserver>> observers_;
  std::vector<std::shared_ptr<CommandInbox>> inboxes_;

  std::thread gate_thread_, slam_thread_, watchdog_thread_, notifier_thread_;
  std::atomic<bool> started_{false};
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  bool running_ = true;
  std::mutex stop_mutex_;
  RunSummary summary_;
  std::atomic<bool> self_stop_{false};
  std::mutex self_stop_mutex_;
  std::string self_stop_detail_;

  std::atomic<std::uint64_t> next_sequence_{0};
  std::atomic<std::uint64_t> frames_in_{0}, kept_{0}, processed_{0}, dropped_below_{0},
      dropped_input_{0}, dropped_slam_{0}, dropped_invalid_{0}, dropped_fixed_{0},
      dropped_stopped_{0}, source_skipped_{0}, slam_failures_{0}, tracking_lost_{0},
      switches_{0};
  std::atomic<std::uint32_t> active_{0};  // the profile the gate asks for (switcher's choice)

  // Gate thread only.
  std::array<FrameSignature, 3> signatures_;
  int ref_ = -1;   // signature of the last kept frame (the reference)
  int prev_ = -1;  // signature of the previous gated frame (consecutive divergence)
  double first_t_s_ = 0.0;
  bool have_first_t_ = false;
  double last_t_s_ = kNotComputed;
  double last_pushed_t_ = kNotComputed;
  double last_soc_ = kNotComputed;
  bool battery_fallback_ = false;
  bool out_of_envelope_ = false;
  policies::Thresholds last_tau_{kNotComputed, kNotComputed};
  std::int64_t last_state_ns_ = 0;
  std::int64_t start_wall_ns_ = 0;
  std::unique_ptr<detail::LatencyHistogram> gate_work_hist_, decision_hist_;
  double frame_energy_total_ = 0.0;
  std::atomic<bool> reset_gate_requested_{false};

  // SLAM thread -> gate thread: energy of processed frames.
  std::mutex energy_mutex_;
  double energy_pending_j_ = 0.0;
  double energy_pending_t_s_ = 0.0;
  int energy_pending_frames_ = 0;

  // SLAM thread only.
  bool pipeline_started_ = false;
  std::uint32_t current_profile_ = 0;
  Eigen::Isometry3d last_good_pose_ = Eigen::Isometry3d::Identity();
  std::uint64_t restarts_ = 0;
  std::vector<std::uint64_t> frames_per_profile_;
  std::unique_ptr<detail::LatencyHistogram> slam_hist_, pose_hist_;

  // SLAM thread <-> watchdog.
  std::mutex watchdog_mutex_;
  std::condition_variable watchdog_cv_;
  bool watchdog_stop_ = false;
  std::uint64_t call_id_ = 0;
  std::uint64_t busy_call_ = 0;
  std::uint64_t stalled_call_ = 0;
  std::int64_t busy_since_ns_ = 0;
  std::int64_t busy_index_ = -1;
  std::atomic<bool> slam_stalled_{false};

  mutable std::mutex state_mutex_;
  RuntimeState state_;
  bool state_pending_ = false;
};

Runtime::Runtime(RuntimeOptions options, std::unique_ptr<slam::Pipeline> pipeline,
                 std::vector<RuntimeProfile> profiles, std::unique_ptr<BatteryReader> battery)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(pipeline), std::move(profiles),
                                   std::move(battery))) {}
Runtime::~Runtime() = default;
void Runtime::add_observer(std::shared_ptr<RuntimeObserver> o) { impl_->add_observer(std::move(o)); }
void Runtime::add_command_inbox(std::shared_ptr<CommandInbox> inbox) {
  impl_->add_command_inbox(std::move(inbox));
}
void Runtime::start() { impl_->start(); }
PushResult Runtime::push(Frame&& frame) { return impl_->push(std::move(frame)); }
CommandResult Runtime::submit(const Command& c) { return impl_->submit(c); }
RunSummary Runtime::stop(StopReason reason, std::string detail) {
  return impl_->stop(reason, std::move(detail));
}
RunSummary Runtime::run_source(FrameSource& source, const std::atomic<bool>* interrupt) {
  return impl_->run_source(source, interrupt);
}
bool Runtime::stopping() const { return impl_->stopping(); }
RuntimeState Runtime::state() const { return impl_->state(); }
const std::vector<RuntimeProfile>& Runtime::profiles() const { return impl_->profiles(); }
const RuntimeOptions& Runtime::options() const { return impl_->options(); }
bool Runtime::using_default_profile() const { return impl_->using_default_profile(); }

}  // namespace slamadapt::runtime
