// A RuntimeObserver that keeps everything it is given, for tests of the runtime (the notifier
// thread writes; the test reads after Runtime::stop(), or under `mutex`).
#pragma once

#include <mutex>
#include <vector>

#include "slamadapt/runtime/core/runtime.hpp"

namespace slamadapt::test {

struct RecordingObserver final : runtime::RuntimeObserver {
  std::mutex mutex;
  std::vector<runtime::FrameDecision> decisions;
  std::vector<runtime::FramePose> poses;
  std::vector<runtime::AdaptationEvent> events;
  std::vector<runtime::RuntimeState> states;
  void on_decision(const runtime::FrameDecision& d) override {
    std::lock_guard l(mutex);
    decisions.push_back(d);
  }
  void on_pose(const runtime::FramePose& p) override {
    std::lock_guard l(mutex);
    poses.push_back(p);
  }
  void on_event(const runtime::AdaptationEvent& e) override {
    std::lock_guard l(mutex);
    events.push_back(e);
  }
  void on_state(const runtime::RuntimeState& s) override {
    std::lock_guard l(mutex);
    states.push_back(s);
  }
  int count(runtime::EventKind k) {
    std::lock_guard l(mutex);
    int n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
};

}  // namespace slamadapt::test
