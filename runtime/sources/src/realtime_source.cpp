// Real-time playback wrapper (see realtime_source.hpp for the picture).
#include "slamadapt/runtime/sources/realtime_source.hpp"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace slamadapt::runtime {

struct RealTimeSource::State {
  struct Slot {
    PullResult result;
    Frame frame;
  };

  std::unique_ptr<FrameSource> inner;
  SourceInfo info;
  double speed = 1.0;
  double max_gap_s = 10.0;

  mutable std::mutex mutex;
  std::condition_variable changed;
  std::vector<Slot> ring;  // capacity slots; [head, head + size) are queued, oldest first
  std::size_t head = 0;
  std::size_t size = 0;
  bool stop = false;       // set by the destructor or interrupt()
  bool finished = false;   // the producer pushed kEnd / kFailed and exited
  bool pulled = false;     // the consumer has called next(): the schedule may start
  SourceCounters counters;
  std::thread producer;

  // Producer side: swaps `slot` into the queue tail, overwriting the oldest entry when full.
  void push(Slot& slot) {
    std::lock_guard lock(mutex);
    if (size == ring.size()) {
      if (ring[head].result.status == PullStatus::kFrame) ++counters.untaken;
      head = (head + 1) % ring.size();
      --size;
    }
    Slot& tail = ring[(head + size) % ring.size()];
    std::swap(tail.result, slot.result);
    std::swap(tail.frame, slot.frame);
    ++size;
    changed.notify_all();
  }

  void run() {
    using Clock = std::chrono::steady_clock;
    Slot slot;
    bool started = false;
    Clock::time_point t0_wall;
    double t0_stream = 0.0;
    double t_last_stream = 0.0;
    for (;;) {
      {
        std::lock_guard lock(mutex);
        if (stop) return;
      }
      slot.result = inner->next(slot.frame);
      const PullStatus status = slot.result.status;
      if (status == PullStatus::kFrame && std::isfinite(slot.frame.t_s)) {
        const double t = slot.frame.t_s;
        const double step = t - t_last_stream;
        if (!started || std::fabs(step) > max_gap_s) {
          if (started) {
            std::lock_guard lock(mutex);
            ++counters.gaps_skipped;
          }
          if (!started) {  // the first frame waits for the consumer's first pull
            std::unique_lock lock(mutex);
            changed.wait(lock, [&] { return pulled || stop; });
            if (stop) return;
          }
          started = true;  // the schedule (re)starts from this frame
          t0_wall = Clock::now();
          t0_stream = t;
        }
        t_last_stream = t;
        const auto due = t0_wall + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>((t - t0_stream) / speed));
        std::unique_lock lock(mutex);
        if (changed.wait_until(lock, due, [&] { return stop; })) return;
      }
      push(slot);
      if (status == PullStatus::kEnd || status == PullStatus::kFailed) {
        std::lock_guard lock(mutex);
        finished = true;
        return;
      }
    }
  }
};

RealTimeSource::RealTimeSource(std::unique_ptr<FrameSource> inner, const SourceOptions& options)
    : state_(std::make_unique<State>()) {
  options.validate();
  state_->inner = std::move(inner);
  state_->info = state_->inner->info();
  state_->info.description += ", real-time playback";
  if (options.speed != 1.0) state_->info.description += " x" + std::to_string(options.speed);
  state_->speed = options.speed;
  if (!(options.max_realtime_gap_s > 0.0)) {
    throw std::invalid_argument("SourceOptions::max_realtime_gap_s must be > 0, got " +
                                std::to_string(options.max_realtime_gap_s));
  }
  state_->max_gap_s = options.max_realtime_gap_s;
  state_->ring.resize(options.queue_capacity);
  state_->producer = std::thread([s = state_.get()] { s->run(); });
}

RealTimeSource::~RealTimeSource() {
  {
    std::lock_guard lock(state_->mutex);
    state_->stop = true;
  }
  state_->changed.notify_all();
  state_->producer.join();
}

const SourceInfo& RealTimeSource::info() const { return state_->info; }

PullResult RealTimeSource::next(Frame& frame) {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  if (!s.pulled) {
    s.pulled = true;
    s.changed.notify_all();
  }
  s.changed.wait(lock, [&] { return s.size > 0 || s.stop; });
  if (s.size == 0) return {PullStatus::kEnd, "interrupted"};
  State::Slot& slot = s.ring[s.head];
  PullResult result = slot.result;
  if (result.status == PullStatus::kEnd || result.status == PullStatus::kFailed) {
    return result;  // left in the queue: every later call sees the end too
  }
  std::swap(frame, slot.frame);
  s.head = (s.head + 1) % s.ring.size();
  --s.size;
  if (result.status == PullStatus::kFrame) ++s.counters.delivered;
  if (result.status == PullStatus::kSkipped) ++s.counters.skipped;
  return result;
}

void RealTimeSource::interrupt() {
  {
    std::lock_guard lock(state_->mutex);
    state_->stop = true;
  }
  state_->changed.notify_all();
}

SourceCounters RealTimeSource::counters() const {
  std::lock_guard lock(state_->mutex);
  return state_->counters;
}

std::unique_ptr<FrameSource> make_realtime(std::unique_ptr<FrameSource> inner,
                                           const SourceOptions& options) {
  return std::make_unique<RealTimeSource>(std::move(inner), options);
}

}  // namespace slamadapt::runtime
