// Internal: the runtime's frame buffers. push() swaps the caller's frame into a free slot; the slot
// index travels through the queues; whoever is last to need the frame (the gate for a dropped
// frame, the SLAM stage for a kept one) releases the slot. Sized once: the steady state never
// allocates.
#pragma once

#include <cassert>
#include <cstdint>
#include <vector>

#include "slamadapt/runtime/core/queue.hpp"
#include "slamadapt/base/frame.hpp"

namespace slamadapt::runtime::detail {

class FramePool {
 public:
  explicit FramePool(std::size_t slots) : frames_(slots), free_(slots) {
    for (std::uint32_t i = 0; i < slots; ++i) (void)free_.try_push(std::uint32_t(i));
  }

  /// A free slot, or false when every slot is in flight. Any thread.
  [[nodiscard]] bool acquire(std::uint32_t& slot) { return free_.try_pop(slot) == PopStatus::kValue; }
  /// Returns a slot. Any thread.
  void release(std::uint32_t slot) {
    const bool ok = free_.try_push(std::uint32_t(slot));
    assert(ok && "the free list holds every slot");
    (void)ok;
  }
  Frame& operator[](std::uint32_t slot) { return frames_[slot]; }
  const Frame& operator[](std::uint32_t slot) const { return frames_[slot]; }

 private:
  std::vector<Frame> frames_;
  BoundedQueue<std::uint32_t> free_;
};

}  // namespace slamadapt::runtime::detail
