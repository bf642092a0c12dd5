// The runtime: builds its stages and runs their life cycle. Each stage owns its thread(s), state
// and queue (stages/); they share only the frame pool and the event sink. See runtime.hpp for the
// data flow and the full policies.
#include "slamadapt/runtime/core/runtime.hpp"

#include <chrono>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/interrupt_watcher.hpp"
#include "slamadapt/runtime/sources/source.hpp"
#include "stages/event_sink.hpp"
#include "stages/frame_pool.hpp"
#include "stages/gate_stage.hpp"
#include "stages/profile_table.hpp"
#include "stages/slam_stage.hpp"

namespace slamadapt::runtime {

namespace {

/// A battery that always reads full, for embedding code that passes none.
class FullBattery final : public BatteryReader {
 public:
  BatteryReading read(double /*t_s*/) override { return {1.0, BatteryStatus::kOk, ""}; }
  std::string describe() const override { return "none (treated as full)"; }
};

const RuntimeOptions& validated(const RuntimeOptions& o) {
  o.validate();
  return o;
}

}  // namespace

std::string_view to_string(FaultPolicy policy) {
  return policy == FaultPolicy::kStop ? "stop" : "restart";
}

std::optional<FaultPolicy> parse_fault_policy(std::string_view name) {
  if (name == "restart") return FaultPolicy::kRestartPipeline;
  if (name == "stop") return FaultPolicy::kStop;
  return std::nullopt;
}

std::string_view to_string(StopReason r) {
  switch (r) {
    case StopReason::kRequested: return "requested";
    case StopReason::kSourceEnded: return "source_ended";
    case StopReason::kSourceFailed: return "source_failed";
    case StopReason::kSlamFault: return "slam_fault";
    case StopReason::kProfilesRefused: return "profiles_refused";
  }
  return "unknown";
}

policies::GateOptions default_gate_options() {
  policies::GateOptions o;
  o.budget.rule = policies::BudgetRule::kPath;
  return o;
}

profiles::RunDivergence run_divergence(const RuntimeOptions& options) {
  profiles::RunDivergence run;
  run.intensity = std::string(to_string(options.intensity_measure));
  run.depth = std::string(to_string(Measure::kDepthKl));
  run.stride = options.switcher_stride;
  run.statistic = options.switcher.statistic_spec();
  return run;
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
  rule(max_stamp_step_s > 0.0 && !std::isnan(max_stamp_step_s),
       "max_stamp_step_s: must be > 0");
  if (const std::string cpus = affinity_problem(cpu_affinity); !cpus.empty()) {
    problems << "RuntimeOptions.cpu_affinity: " << cpus << "\n";
  }
  rule(slam_watchdog_timeout_s > 0.0 && std::isfinite(slam_watchdog_timeout_s),
       "slam_watchdog_timeout_s: must be > 0 and finite");
  rule(max_pipeline_restarts >= 0, "max_pipeline_restarts: must be >= 0");
  rule(state_period_s > 0.0, "state_period_s: must be > 0");
  rule(notice_queue_capacity >= 16, "notice_queue_capacity: must be >= 16");
  rule(divergence.measures.has(intensity_measure),
       "intensity_measure: must be one of divergence.measures");
  rule(intensity_measure != Measure::kDepthKl, "intensity_measure: must be an intensity measure");
  rule(gate.mode != policies::GateMode::kBudget || !budget_measures.empty(),
       "budget_measures: the budget gate needs at least one measure");
  // Every sub-option's problems at once, not only the first failing struct's.
  const auto collect = [&](auto&& validate) {
    try {
      validate();
    } catch (const std::invalid_argument& e) {
      problems << e.what() << "\n";
    }
  };
  collect([&] { gate.validate(); });
  collect([&] { switcher.validate(); });
  collect([&] { targets.validate(); });
  collect([&] { energy_model.validate(); });
  collect([&] { divergence.validate(); });
  std::string text = problems.str();
  if (!text.empty()) {
    text.pop_back();
    throw std::invalid_argument(text);
  }
}

class Runtime::Impl {
 public:
  Impl(RuntimeOptions opts, std::unique_ptr<slam::Pipeline> pipe,
       std::vector<profiles::Profile> profs, std::unique_ptr<BatteryReader> bat)
      : options_(validated(opts)),
        battery_(bat ? std::move(bat) : std::make_unique<FullBattery>()),
        profiles_(make_profiles(profs, pipe)),
        pool_(options_.input_queue_capacity + options_.slam_queue_capacity + 3),
        sink_(options_.notice_queue_capacity, options_.block_when_full),
        slam_(options_, std::move(pipe), profiles_, pool_, sink_, from_slam_,
              [this](std::string why) { self_stop(StopReason::kSlamFault, std::move(why)); }),
        gate_(options_, profiles_, *battery_, pool_, sink_, from_slam_, slam_) {}

  ~Impl() {
    if (started_ && !stopped_) stop(StopReason::kRequested, {});
  }

  void add_observer(std::shared_ptr<RuntimeObserver> o) {
    if (started_) throw std::logic_error("Runtime::add_observer: call it before start()");
    sink_.add_observer(std::move(o));
  }
  void add_command_inbox(std::shared_ptr<CommandInbox> inbox) {
    if (started_) throw std::logic_error("Runtime::add_command_inbox: call it before start()");
    gate_.add_command_inbox(std::move(inbox));
  }

  void start() {
    if (started_.exchange(true)) throw std::logic_error("Runtime::start: already started");
    start_wall_ns_ = detail::steady_ns();
    {
      AdaptationEvent e;
      e.kind = EventKind::kStarted;
      e.from_profile = profiles_.names[gate_.active()];
      std::ostringstream why;
      why << "pipeline " << slam_.pipeline_name() << "; " << profiles_.size() << " profile(s):";
      for (const auto& n : profiles_.names) why << ' ' << n;
      if (profiles_.default_profile) {
        why << " (no profile given: the pipeline's default parameters)";
      }
      why << "; battery " << battery_->describe() << "; gate " << gate_spec(options_)
          << "; switching " << (options_.switching ? "on" : "off");
      e.reason = why.str();
      sink_.post_event(std::move(e));
    }
    for (const std::string& note : options_.start_notes) {
      AdaptationEvent e;
      e.kind = EventKind::kProfilesWarning;
      e.from_profile = profiles_.names[gate_.active()];
      e.reason = note;
      sink_.post_event(std::move(e));
    }
    if (std::string unmet = unmet_targets(profiles_.profiles, options_.targets); !unmet.empty()) {
      AdaptationEvent e;
      e.kind = EventKind::kNoEligibleProfile;
      e.from_profile = profiles_.names[gate_.active()];
      e.reason = std::move(unmet);
      sink_.post_event(std::move(e));
    }
    gate_.publish_state(true);
    sink_.start(options_.cpu_affinity.gate);
    slam_.start();
    gate_.start();
  }

  PushResult push(Frame&& frame) {
    if (!started_ || stopping_.load(std::memory_order_acquire)) return PushResult::kRefused;
    if (!first_pushed_.exchange(true) && !first_frame(frame)) return PushResult::kRefused;
    return gate_.push(std::move(frame));
  }

  /// Keeps the first frame's camera for the summary and applies RuntimeOptions::camera_check:
  /// false when the run stops for it.
  bool first_frame(const Frame& frame) {
    const Intrinsics& k = frame.intrinsics;
    const profiles::CameraInfo seen{frame.width(), frame.height(), k.fx, k.fy, k.cx, k.cy};
    {
      std::lock_guard lock(camera_mutex_);
      camera_ = seen;
    }
    const RuntimeOptions::FirstFrameCameraCheck& check = options_.camera_check;
    if (!check.enabled) return true;
    std::string m = profiles::camera_mismatch(check.camera, seen, check.file);
    if (m.empty()) return true;
    m = "at the first frame: " + m;
    if (check.strict) {
      m += " (refused: profiles strict; give a file made for this camera, or run without profiles)";
    } else {
      m += ": its bounds and metrics may not hold here";
    }
    AdaptationEvent e;
    e.kind = EventKind::kProfilesWarning;
    e.t_s = frame.t_s;
    e.reason = m;
    (void)report_event(std::move(e));
    if (!check.strict) return true;
    self_stop(StopReason::kProfilesRefused, std::move(m));
    return false;
  }

  CommandResult submit(const Command& c) { return gate_.submit(c, started_.load()); }

  bool report_event(AdaptationEvent&& e) {
    std::lock_guard lock(report_mutex_);
    if (!started_ || reports_closed_) return false;
    if (e.from_profile.empty()) e.from_profile = profiles_.names[gate_.active()];
    sink_.post_event(std::move(e));
    return true;
  }

  RunSummary stop(StopReason reason, std::string detail) {
    std::lock_guard lock(stop_mutex_);
    if (stopped_) return summary_;
    stopped_ = true;
    RunSummary& s = summary_;
    if (!started_) {
      s.stop_reason = reason;
      s.stop_detail = std::move(detail);
      s.battery = battery_->describe();
      s.final_profile = profiles_.names[gate_.active()];
      return s;
    }
    stopping_.store(true, std::memory_order_release);
    gate_.close_input();
    gate_.join();    // drains the input queue
    slam_.finish();  // drains the SLAM queue, joins the SLAM thread and the watchdog
    if (self_stop_) {
      std::lock_guard sl(self_stop_mutex_);
      reason = self_stop_reason_;
      detail = self_stop_detail_;
    }
    gate_.finish(/*running=*/false);
    {
      std::lock_guard report_lock(report_mutex_);  // no outside event after kStopped
      reports_closed_ = true;
    }
    {
      AdaptationEvent e;
      e.kind = EventKind::kStopped;
      e.t_s = gate_.last_t_s();
      e.from_profile = profiles_.names[gate_.active()];
      e.reason = std::string(to_string(reason)) + (detail.empty() ? "" : ": " + detail);
      sink_.post_event(std::move(e));
    }
    sink_.finish();

    s.stop_reason = reason;
    s.stop_detail = std::move(detail);
    s.counters = sink_.counters().snapshot();
    s.pipeline_restarts = slam_.restarts();
    s.notices_dropped = sink_.notices_dropped();
    s.frames_per_profile = slam_.frames_per_profile();
    s.final_profile = profiles_.names[gate_.active()];
    {
      std::lock_guard camera_lock(camera_mutex_);
      s.camera = camera_;
    }
    s.stream_duration_s = gate_.have_frames() ? gate_.last_t_s() - gate_.first_t_s() : 0.0;
    s.wall_duration_s = detail::ms_between(start_wall_ns_, detail::steady_ns()) * 1e-3;
    s.slam_ms = slam_.slam_ms();
    s.slam_cpu_ms = slam_.slam_cpu_ms();
    s.gate_work_ms = gate_.gate_work_ms();
    s.gate_cpu_ms = gate_.gate_cpu_ms();
    s.decision_latency_ms = gate_.decision_latency_ms();
    s.pose_latency_ms = slam_.pose_latency_ms();
    s.energy_used_j = battery_->energy_used_j();
    s.frame_energy_j = gate_.frame_energy_total_j();
    s.final_state_of_charge = gate_.last_soc();
    s.battery = battery_->describe();
    return s;
  }

  RunSummary run_source(FrameSource& source, const std::atomic<bool>* interrupt) {
    if (!started_) start();
    // A source can block in next() for long (real-time playback of a gap, a camera that went
    // quiet): the watcher passes the interrupt on to it, so the first Ctrl-C ends the run.
    InterruptWatcher watcher(source, interrupt);
    Frame frame;
    StopReason reason = StopReason::kRequested;
    std::string detail = "interrupted";
    double last_pushed_t = kNotComputed;
    std::int64_t pushed = 0, skipped = 0;
    std::string first_skip;
    try {
      for (;;) {
        if (interrupt != nullptr && interrupt->load()) break;
        if (stopping()) {
          detail.clear();
          break;
        }
        const PullResult r = source.next(frame);
        if (interrupt != nullptr && interrupt->load()) break;
        if (r.status == PullStatus::kFrame) {
          last_pushed_t = frame.t_s;
          ++pushed;
          (void)push(std::move(frame));
        } else if (r.status == PullStatus::kSkipped) {
          sink_.counters().source_skipped.fetch_add(1);
          if (skipped++ == 0) first_skip = r.reason;
        } else if (r.status == PullStatus::kEnd) {
          reason = StopReason::kSourceEnded;
          detail = source.info().uri + (r.reason.empty() ? std::string() : ": " + r.reason);
          if (pushed == 0 && skipped > 0) {  // not one usable frame: that is a failure
            reason = StopReason::kSourceFailed;
            detail = "no usable frame: all " + std::to_string(skipped) +
                     " frames of the source were skipped; the first: " + first_skip;
          }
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
      e.t_s = last_pushed_t;
      e.reason = detail;
      sink_.post_event(std::move(e));
    }
    return stop(reason, std::move(detail));
  }

  bool stopping() const { return stopping_.load() || self_stop_.load(); }
  RuntimeState state() const { return sink_.state(); }
  const std::vector<profiles::Profile>& profiles() const { return profiles_.profiles; }
  const RuntimeOptions& options() const { return options_; }
  bool using_default_profile() const { return profiles_.default_profile; }
  void export_map(const std::string& ply_path) const { slam_.export_map(ply_path); }

 private:
  static detail::ProfileTable make_profiles(std::vector<profiles::Profile>& profs,
                                            const std::unique_ptr<slam::Pipeline>& pipe) {
    if (!pipe) throw std::invalid_argument("Runtime: no pipeline given");
    return detail::make_profile_table(std::move(profs), *pipe);
  }

  /// The run cannot go on (the SLAM stage: FaultPolicy::kStop, too many restarts; the first
  /// frame's camera refused): push() refuses from now on, the gate drains and ends, and
  /// run_source() stops with `reason`. The first call wins.
  void self_stop(StopReason reason, std::string why) {
    {
      std::lock_guard lock(self_stop_mutex_);
      if (self_stop_) return;
      self_stop_reason_ = reason;
      self_stop_detail_ = std::move(why);
    }
    self_stop_ = true;
    gate_.close_input();
  }

  // Construction order is the order below: the stages refer to what is above them.
  RuntimeOptions options_;
  std::unique_ptr<BatteryReader> battery_;
  detail::ProfileTable profiles_;
  detail::FramePool pool_;
  detail::EventSink sink_;
  detail::SlamMailbox from_slam_;  // SLAM stage -> gate stage
  detail::SlamStage slam_;
  detail::GateStage gate_;

  std::atomic<bool> started_{false};
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  std::mutex stop_mutex_;
  std::mutex report_mutex_;     // report_event() against stop()'s closing of the event stream
  bool reports_closed_ = false;  // guarded by report_mutex_
  RunSummary summary_;
  std::atomic<bool> self_stop_{false};
  std::mutex self_stop_mutex_;
  StopReason self_stop_reason_ = StopReason::kSlamFault;
  std::string self_stop_detail_;
  std::atomic<bool> first_pushed_{false};
  std::mutex camera_mutex_;
  profiles::CameraInfo camera_;  // guarded by camera_mutex_
  std::int64_t start_wall_ns_ = 0;
};

Runtime::Runtime(RuntimeOptions options, std::unique_ptr<slam::Pipeline> pipeline,
                 std::vector<profiles::Profile> profiles, std::unique_ptr<BatteryReader> battery)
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
bool Runtime::report_event(AdaptationEvent event) { return impl_->report_event(std::move(event)); }
RunSummary Runtime::stop(StopReason reason, std::string detail) {
  return impl_->stop(reason, std::move(detail));
}
RunSummary Runtime::run_source(FrameSource& source, const std::atomic<bool>* interrupt) {
  return impl_->run_source(source, interrupt);
}
bool Runtime::stopping() const { return impl_->stopping(); }
RuntimeState Runtime::state() const { return impl_->state(); }
const std::vector<profiles::Profile>& Runtime::profiles() const { return impl_->profiles(); }
const RuntimeOptions& Runtime::options() const { return impl_->options(); }
bool Runtime::using_default_profile() const { return impl_->using_default_profile(); }
void Runtime::export_map(const std::string& ply_path) const { impl_->export_map(ply_path); }

}  // namespace slamadapt::runtime
