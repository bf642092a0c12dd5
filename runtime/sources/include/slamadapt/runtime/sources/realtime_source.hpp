// Real-time playback: frames of a recorded source delivered at their recorded times, whether or not
// the consumer keeps up, like a live camera. The clock starts at the consumer's first next() (the
// first frame is read ahead and waits for it), so a slow start-up loses no frames.
//
//   producer thread (owned, joined)              consumer (caller of next())
//   inner.next() -> wait until t0 + (t - t_first)/speed -> push ─▶ [ring of `capacity` slots] ─▶ pop
//                                                 full: overwrite the oldest, ++untaken
//
// A stamp step longer than SourceOptions::max_realtime_gap_s (or a stamp that is not finite) is not
// waited for: the frame goes out at once and the schedule restarts from it (++gaps_skipped), so a
// bad or paused recording never hangs the playback. interrupt() ends every wait at once.
//
// Slots are Frames allocated once; push and pop swap buffers with the caller's Frame, so the steady
// state does not allocate (after the first `capacity + 2` frames). Skipped frames and the end of
// the stream travel through the same queue, in order.
#pragma once

#include <memory>

#include "slamadapt/runtime/sources/source.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime {

class RealTimeSource final : public FrameSource {
 public:
  /// Starts the producer thread at once; it reads the first frame ahead, and the schedule starts
  /// from it at the first next().
  RealTimeSource(std::unique_ptr<FrameSource> inner, const SourceOptions& options);
  /// Stops and joins the producer thread.
  ~RealTimeSource() override;
  RealTimeSource(const RealTimeSource&) = delete;
  RealTimeSource& operator=(const RealTimeSource&) = delete;

  const SourceInfo& info() const override;
  /// Blocks until the queue has an entry (or interrupt()). Thread-safe against the producer; one
  /// consumer only.
  PullResult next(Frame& frame) override;
  /// Stops the producer's wait and the consumer's: next() returns kEnd ("interrupted").
  void interrupt() override;
  /// delivered/skipped as taken by the consumer; untaken = frames overwritten in the queue.
  SourceCounters counters() const override;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace slamadapt::runtime
