// Internal: what the runtime's stages hand each other. Everything here is a small value type that
// moves without allocating (queues hold these, never frames: frames stay in the FramePool).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <string>

#include "slamadapt/runtime/core/events.hpp"

namespace slamadapt::runtime::detail {

inline std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
inline std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
inline double ms_between(std::int64_t from_ns, std::int64_t to_ns) {
  return static_cast<double>(to_ns - from_ns) * 1e-6;
}
/// CPU time of the calling thread, ms: a stage's own work, without the time it was preempted.
inline double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// A pushed frame waiting for the gate: its pool slot and its place in the stream.
struct InputEntry {
  std::uint32_t slot = 0;
  std::uint64_t sequence = 0;
  std::int64_t arrival_ns = 0;
};

/// A frame dropped before the gate saw it (input queue full); the gate thread reports it.
struct DropNote {
  std::uint64_t sequence = 0;
  double t_s = 0.0;
  std::int64_t index = -1;
  std::int64_t arrival_ns = 0;
};

/// A kept frame waiting for SLAM.
struct SlamEntry {
  std::uint32_t slot = 0;
  std::uint64_t sequence = 0;
  std::int64_t arrival_ns = 0;
  std::uint32_t profile = 0;  ///< the profile the gate wants this frame processed with
  double t_s = 0.0;
  std::int64_t index = -1;
};

/// A frame notice for observers. Trivially movable: moving one never allocates.
struct Notice {
  enum class Kind : std::uint8_t { kDecision, kPose } kind = Kind::kDecision;
  FrameDecision decision;
  FramePose pose;
};

}  // namespace slamadapt::runtime::detail
