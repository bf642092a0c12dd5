#include "event_sink.hpp"

#include <chrono>

#include "slamadapt/base/threads.hpp"

namespace slamadapt::runtime::detail {

FrameCounters RunCounters::snapshot() const {
  FrameCounters c;
  c.frames_in = frames_in.load();
  c.kept_by_gate = kept.load();
  c.processed = processed.load();
  c.dropped_below_threshold = dropped_below.load();
  c.dropped_input_queue_full = dropped_input.load();
  c.dropped_slam_queue_full = dropped_slam.load();
  c.dropped_invalid = dropped_invalid.load();
  c.dropped_fixed_rate = dropped_fixed.load();
  c.dropped_runtime_stopped = dropped_stopped.load();
  c.source_skipped = source_skipped.load();
  c.slam_failures = slam_failures.load();
  c.tracking_lost = tracking_lost.load();
  c.profile_switches = switches.load();
  return c;
}

EventSink::EventSink(std::size_t notice_capacity, bool block_when_full)
    : block_when_full_(block_when_full), notices_(notice_capacity), events_(1024) {}

EventSink::~EventSink() {
  if (notifier_.joinable()) finish();
}

void EventSink::add_observer(std::shared_ptr<RuntimeObserver> observer) {
  if (observer) observers_.push_back(std::move(observer));
}

void EventSink::start(const std::vector<int>& cpus) {
  notifier_ = std::thread([this, cpus] {
    name_this_thread("sa-notify");
    (void)pin_this_thread(cpus);  // checked by RuntimeOptions::validate
    notifier_loop();
  });
}

void EventSink::finish() {
  events_.close();
  notices_.close();
  if (notifier_.joinable()) notifier_.join();
}

void EventSink::post_event(AdaptationEvent&& e) {
  std::lock_guard lock(event_mutex_);
  e.sequence = event_sequence_++;
  e.wall_ns = wall_ns();
  (void)events_.push_wait(std::move(e));
}

void EventSink::post_notice(Notice&& n) {
  if (block_when_full_) {
    (void)notices_.push_wait(std::move(n));
  } else {
    Notice dropped;
    (void)notices_.push_drop_oldest(std::move(n), dropped);
  }
}

void EventSink::post_state(const RuntimeState& s) {
  std::lock_guard lock(state_mutex_);
  state_ = s;
  state_pending_ = true;
}

void EventSink::post_unprocessed(const SlamEntry& se, DecisionReason reason,
                                 const std::string& profile) {
  (reason == DecisionReason::kSlamQueueFull ? counters_.dropped_slam : counters_.dropped_stopped)
      .fetch_add(1);
  Notice n;
  n.kind = Notice::Kind::kDecision;
  n.decision.t_s = se.t_s;
  n.decision.index = se.index;
  n.decision.sequence = se.sequence;
  n.decision.kept = false;
  n.decision.reason = reason;
  n.decision.active_profile = profile;  // battery_soc stays NaN: not known on every thread
  n.decision.wall_ns = wall_ns();
  post_notice(std::move(n));
}

RuntimeState EventSink::state() const {
  std::lock_guard lock(state_mutex_);
  return state_;
}

void EventSink::deliver_events() {
  AdaptationEvent e;
  while (events_.try_pop(e) == PopStatus::kValue) {
    for (auto& o : observers_) o->on_event(e);
  }
}

void EventSink::deliver_state() {
  RuntimeState s;
  {
    std::lock_guard lock(state_mutex_);
    if (!state_pending_) return;
    state_pending_ = false;
    s = state_;
  }
  for (auto& o : observers_) o->on_state(s);
}

void EventSink::notifier_loop() {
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
      break;  // finish() closes events before notices, so nothing can follow
    }
  }
}

}  // namespace slamadapt::runtime::detail
