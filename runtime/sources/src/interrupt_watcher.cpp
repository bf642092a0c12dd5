#include "slamadapt/runtime/sources/interrupt_watcher.hpp"

#include <chrono>

namespace slamadapt::runtime {

InterruptWatcher::InterruptWatcher(FrameSource& source, const std::atomic<bool>* stop) {
  if (stop == nullptr) return;
  thread_ = std::thread([this, &source, stop] {
    std::unique_lock lock(mutex_);
    while (!done_) {
      if (stop->load()) {
        source.interrupt();
        return;
      }
      done_changed_.wait_for(lock, std::chrono::milliseconds(20));
    }
  });
}

InterruptWatcher::~InterruptWatcher() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    done_ = true;
  }
  done_changed_.notify_all();
  thread_.join();
}

}  // namespace slamadapt::runtime
