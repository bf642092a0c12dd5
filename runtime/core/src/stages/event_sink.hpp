// Internal: where the stages' record of the run goes — frame notices (decisions, poses), adaptation
// events, the state snapshot and the run's counters — and the notifier thread that hands them to the
// observers. Any stage may post from its own thread; observers run on the notifier thread only, so a
// slow observer never stalls the frame path.
//
// Full policies: events are never dropped (posting waits for room); frame notices drop their oldest
// when full (live) or wait (block_when_full). stop order: finish() closes events, then notices, then
// joins the notifier, which delivers what is left first.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "slamadapt/runtime/core/queue.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "stage_types.hpp"

namespace slamadapt::runtime::detail {

/// The run's frame counters, written by whichever stage decided (relaxed atomics).
struct RunCounters {
  std::atomic<std::uint64_t> frames_in{0}, kept{0}, processed{0}, dropped_below{0},
      dropped_input{0}, dropped_slam{0}, dropped_invalid{0}, dropped_fixed{0}, dropped_stopped{0},
      source_skipped{0}, slam_failures{0}, tracking_lost{0}, switches{0};
  [[nodiscard]] FrameCounters snapshot() const;
};

class EventSink {
 public:
  EventSink(std::size_t notice_capacity, bool block_when_full);
  EventSink(const EventSink&) = delete;
  EventSink& operator=(const EventSink&) = delete;
  ~EventSink();

  /// Before start().
  void add_observer(std::shared_ptr<RuntimeObserver> observer);
  /// Starts the notifier thread, pinned to `cpus` (none: unpinned).
  void start(const std::vector<int>& cpus = {});
  /// Delivers what is pending and joins the notifier. Nothing may be posted afterwards.
  void finish();

  /// Stamps sequence and wall time; waits for room (events are never dropped). Any thread.
  void post_event(AdaptationEvent&& event);
  /// A frame notice; drops the oldest when full unless block_when_full. Any thread.
  void post_notice(Notice&& notice);
  /// The newest state replaces any not yet delivered. Any thread.
  void post_state(const RuntimeState& state);
  /// A kept frame that SLAM will never process: a second decision says why. Any thread.
  void post_unprocessed(const SlamEntry& entry, DecisionReason reason, const std::string& profile);

  [[nodiscard]] RuntimeState state() const;
  [[nodiscard]] std::uint64_t notices_dropped() const { return notices_.dropped(); }
  RunCounters& counters() { return counters_; }
  [[nodiscard]] const RunCounters& counters() const { return counters_; }

 private:
  void notifier_loop();
  void deliver_events();
  void deliver_state();

  bool block_when_full_;
  RunCounters counters_;
  BoundedQueue<Notice> notices_;
  BoundedQueue<AdaptationEvent> events_;
  std::mutex event_mutex_;
  std::uint64_t event_sequence_ = 0;
  std::vector<std::shared_ptr<RuntimeObserver>> observers_;
  std::thread notifier_;
  mutable std::mutex state_mutex_;
  RuntimeState state_;
  bool state_pending_ = false;
};

}  // namespace slamadapt::runtime::detail
