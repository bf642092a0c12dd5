#include "slamadapt/runtime/dds/dds_runtime.hpp"

#include <string>

namespace slamadapt::runtime {

DdsAttachment::DdsAttachment(Runtime& runtime, std::shared_ptr<DdsBridge> bridge)
    : bridge_(std::move(bridge)) {
  runtime.add_observer(std::make_shared<DdsObserver>(bridge_));
  // Always an inbox: with commands off the bridge still answers each one ("disabled"), and those
  // answers reach events.jsonl through the runtime.
  runtime.add_command_inbox(std::make_shared<DdsCommandInbox>(bridge_));
  watcher_ = std::thread([this, &runtime] { watch_peers(runtime); });
}

DdsAttachment::~DdsAttachment() { stop(); }

void DdsAttachment::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (watcher_.joinable()) watcher_.join();
}

// Each change of the readers matched by the state and events writers becomes a dds_peers event,
// looked at every 200 ms. A reader that came and went between two looks still changes the state
// writer's cumulative count, so it is reported too ("0 -> 0", one more matched so far).
// report_event refuses before start() and once stop() has begun (kStopped stays the last event).
void DdsAttachment::watch_peers(Runtime& runtime) {
  std::uint32_t state_readers = 0, event_readers = 0, state_total = 0;
  std::unique_lock lock(mutex_);
  while (!cv_.wait_for(lock, std::chrono::milliseconds(200), [&] { return stop_; })) {
    const DdsWriterStatus st = bridge_->state_writer_status();
    const DdsWriterStatus ev = bridge_->events_writer_status();
    if (st.matched == state_readers && ev.matched == event_readers &&
        st.matched_total == state_total)
      continue;
    AdaptationEvent e;
    e.kind = EventKind::kDdsPeers;
    e.reason = "DDS readers of state " + std::to_string(state_readers) + " -> " +
               std::to_string(st.matched) + ", of events " + std::to_string(event_readers) +
               " -> " + std::to_string(ev.matched) + " (state readers matched so far: " +
               std::to_string(st.matched_total) + ")";
    // Not started yet (or stopping): the change is reported at the next look, if still running.
    if (!runtime.report_event(std::move(e))) continue;
    state_readers = st.matched;
    event_readers = ev.matched;
    state_total = st.matched_total;
  }
}

}  // namespace slamadapt::runtime
