// Difficulty watch: says when a stream leaves the difficulty range its profiles were validated on.
// Per component (intensity, depth) it keeps the last kWindowFrames finite divergences between
// consecutive frames (NaN: not measured, skipped) and compares their median with the limit, the
// largest divergence of the same kind over the recording (profiles::DifficultyInfo::max): a median
// above it means that for a whole window (1 s at 30 Hz) the stream's typical frame pair was harder
// than the recording's hardest, which never happens on the recording itself. Each component is
// reported once, the first time; a limit that is NaN or infinite is never
// crossed. The median of an even window is the upper middle value. Pure logic: push() neither
// allocates nor throws. One instance per stream, one thread. Docs: docs/profile-format.md.
#pragma once

#include <array>
#include <cstddef>
#include <limits>

namespace slamadapt::policies {

/// The limits, in the measures' units (intensity: the file's intensity measure; depth: depth_kl).
struct DifficultyLimits {
  double intensity = std::numeric_limits<double>::infinity();
  double depth = std::numeric_limits<double>::infinity();
};

/// What one push() found: each component that left the range at this frame for the first time,
/// with its window median (NaN for a component that did not).
struct DifficultyLeft {
  bool intensity = false, depth = false;
  double intensity_median = std::numeric_limits<double>::quiet_NaN();
  double depth_median = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool any() const { return intensity || depth; }
};

class DifficultyWatch {
 public:
  static constexpr std::size_t kWindowFrames = 30;

  explicit DifficultyWatch(DifficultyLimits limits) : limits_(limits) {}

  /// One frame's divergences against the frame before it.
  DifficultyLeft push(double intensity, double depth);

 private:
  struct Window {
    std::array<double, kWindowFrames> values{};
    std::size_t size = 0, next = 0;
    bool reported = false;
    /// Adds v (when finite); true with `median` set when the window is full and its median is
    /// above `limit` for the first time.
    bool left(double v, double limit, double& median);
  };
  DifficultyLimits limits_;
  Window intensity_, depth_;
};

}  // namespace slamadapt::policies
