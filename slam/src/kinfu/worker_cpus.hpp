// Internal to the built-in pipeline: the TBB arena its parallel loops run in, `threads` wide, whose
// worker threads run on the CPUs of the thread that calls process() (slam::Pipeline's contract,
// what `run --cpu-affinity slam=...` relies on).
#pragma once

#include <pthread.h>
#include <sched.h>
#include <tbb/task_arena.h>
#include <tbb/task_scheduler_observer.h>

#include <memory>
#include <mutex>
#include <utility>

#include "slamadapt/base/threads.hpp"

namespace slamadapt::slam::detail {

/// Puts the arena's worker threads on the CPUs of the thread that calls process() (Pipeline's
/// contract): `follow()` is given the caller's affinity, each worker entering the arena takes it.
class FollowCallerCpus final : public tbb::task_scheduler_observer {
 public:
  explicit FollowCallerCpus(tbb::task_arena& arena) : tbb::task_scheduler_observer(arena) {
    observe(true);
  }
  ~FollowCallerCpus() override { observe(false); }

  void follow(const cpu_set_t& set) {
    std::lock_guard lock(mutex_);
    cpus_ = set;
    have_ = true;
  }

  void on_scheduler_entry(bool is_worker) override {
    if (!is_worker) return;
    cpu_set_t set;
    {
      std::lock_guard lock(mutex_);
      if (!have_) return;
      set = cpus_;
    }
    (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  }

 private:
  std::mutex mutex_;
  cpu_set_t cpus_{};
  bool have_ = false;
};

/// The arena and its observer (destroyed before the arena it observes).
class WorkerArena {
 public:
  /// (Re)makes the arena when `threads` changed (0 = all cores).
  void ensure(int threads) {
    if (arena_ && threads_ == threads) return;
    cpus_.reset();
    arena_ = threads > 0 ? std::make_unique<tbb::task_arena>(threads) : std::make_unique<tbb::task_arena>();
    threads_ = threads;
  }
  /// The workers take the calling thread's CPUs (process() calls it before its work). The observer
  /// is made only once a caller runs on fewer CPUs than the process started with: unpinned runs
  /// never have one (oneTBB frees an observer's proxy late, which LeakSanitizer reports).
  void follow_caller() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) return;
    if (!cpus_) {
      if (CPU_COUNT(&set) >= int(slamadapt::process_cpus().size())) return;
      arena_->initialize();
      cpus_ = std::make_unique<FollowCallerCpus>(*arena_);
    }
    cpus_->follow(set);
  }
  template <class F>
  void execute(F&& f) const {
    arena_->execute(std::forward<F>(f));
  }

 private:
  std::unique_ptr<tbb::task_arena> arena_;
  std::unique_ptr<FollowCallerCpus> cpus_;
  int threads_ = -1;
};

}  // namespace slamadapt::slam::detail
