// How a stop reaches a source that waits: while an InterruptWatcher lives, a thread calls
// source.interrupt() once `*stop` becomes true (polled every 20 ms, since a signal handler may only
// set the flag). Used by the Runtime and by record_to_tum; nothing happens when `stop` is null.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

class InterruptWatcher {
 public:
  InterruptWatcher(FrameSource& source, const std::atomic<bool>* stop);
  InterruptWatcher(const InterruptWatcher&) = delete;
  InterruptWatcher& operator=(const InterruptWatcher&) = delete;
  /// Ends the thread (at once: it waits on a condition variable, not a sleep).
  ~InterruptWatcher();

 private:
  std::mutex mutex_;
  std::condition_variable done_changed_;
  bool done_ = false;
  std::thread thread_;
};

}  // namespace slamadapt::runtime
