// A bounded FIFO queue between two threads of the runtime, with a documented full policy.
//
// Storage is a ring of `capacity` slots allocated once in the constructor; push and pop move a value
// into / out of a slot, so with a T whose move does not allocate (indices, small structs, swapped
// vectors) the queue never touches the heap after construction.
//
// Full policy, chosen per call:
// - drop oldest (push_drop_oldest): never waits. When full, the oldest element is moved out to the
//   caller (so it can recycle it and report it) and the new one goes in; `dropped()` counts these.
//   This is the camera side's policy: a producer that must not stall.
// - block (push_wait): waits until there is room or the queue is closed. This is for offline
//   playback, where every frame must reach the consumer and the producer may wait.
//
// Locking: one mutex guards the ring; it is held only for an O(1) move of one element and never while
// waiting for the other side, so a drop-oldest push is bounded in time (no wait on the consumer).
// close() wakes every waiter; after close() pushes are refused and pops drain what is left, then
// return kClosed. Thread-safe for any number of producers and consumers.
#pragma once

#include <cassert>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace slamadapt::runtime {

enum class PushStatus {
  kPushed,         ///< the value is in the queue
  kDroppedOldest,  ///< the value is in the queue; the oldest one was moved out to the caller
  kClosed,         ///< the queue is closed; the value was not taken (still the caller's)
};

enum class PopStatus {
  kValue,    ///< `out` holds the oldest value
  kTimeout,  ///< nothing arrived within the timeout
  kClosed,   ///< closed and empty: nothing more will come
};

template <typename T>
class BoundedQueue {
 public:
  /// `capacity` >= 1 slots, allocated now.
  explicit BoundedQueue(std::size_t capacity) : ring_(capacity) {
    assert(capacity >= 1 && "BoundedQueue capacity must be >= 1");
  }
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  /// Never waits. When full, moves the oldest value into `dropped` and counts it.
  [[nodiscard]] PushStatus push_drop_oldest(T&& value, T& dropped) {
    std::unique_lock lock(mutex_);
    if (closed_) return PushStatus::kClosed;
    PushStatus status = PushStatus::kPushed;
    if (size_ == ring_.size()) {
      dropped = std::move(ring_[head_]);
      head_ = next(head_);
      --size_;
      ++dropped_;
      status = PushStatus::kDroppedOldest;
    }
    put(std::move(value));
    lock.unlock();
    not_empty_.notify_one();
    return status;
  }

  /// Waits for room (or close). Returns kPushed or kClosed.
  [[nodiscard]] PushStatus push_wait(T&& value) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || size_ < ring_.size(); });
    if (closed_) return PushStatus::kClosed;
    put(std::move(value));
    lock.unlock();
    not_empty_.notify_one();
    return PushStatus::kPushed;
  }

  /// Never waits: false when full or closed (the value stays the caller's).
  [[nodiscard]] bool try_push(T&& value) {
    std::unique_lock lock(mutex_);
    if (closed_ || size_ == ring_.size()) return false;
    put(std::move(value));
    lock.unlock();
    not_empty_.notify_one();
    return true;
  }

  /// Waits up to `timeout` for a value.
  template <typename Rep, typename Period>
  [[nodiscard]] PopStatus pop(T& out, std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock lock(mutex_);
    if (!not_empty_.wait_for(lock, timeout, [&] { return closed_ || size_ > 0; })) {
      return PopStatus::kTimeout;
    }
    return take(out, lock);
  }

  /// Waits until a value arrives or the queue is closed and empty.
  [[nodiscard]] PopStatus pop(T& out) {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || size_ > 0; });
    return take(out, lock);
  }

  /// Never waits: kTimeout when empty (and not closed).
  [[nodiscard]] PopStatus try_pop(T& out) {
    std::unique_lock lock(mutex_);
    if (size_ == 0) return closed_ ? PopStatus::kClosed : PopStatus::kTimeout;
    return take(out, lock);
  }

  /// Refuses further pushes and wakes every waiter. Values already queued can still be popped.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  [[nodiscard]] bool closed() const {
    std::lock_guard lock(mutex_);
    return closed_;
  }
  [[nodiscard]] std::size_t size() const {
    std::lock_guard lock(mutex_);
    return size_;
  }
  [[nodiscard]] std::size_t capacity() const { return ring_.size(); }
  /// Values dropped by push_drop_oldest since construction.
  [[nodiscard]] std::uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }

 private:
  [[nodiscard]] std::size_t next(std::size_t i) const { return i + 1 == ring_.size() ? 0 : i + 1; }

  void put(T&& value) {
    std::size_t tail = head_ + size_;
    if (tail >= ring_.size()) tail -= ring_.size();
    ring_[tail] = std::move(value);
    ++size_;
  }

  PopStatus take(T& out, std::unique_lock<std::mutex>& lock) {
    if (size_ == 0) return PopStatus::kClosed;  // woken by close() with nothing left
    out = std::move(ring_[head_]);
    head_ = next(head_);
    --size_;
    lock.unlock();
    not_full_.notify_one();
    return PopStatus::kValue;
  }

  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::vector<T> ring_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace slamadapt::runtime
