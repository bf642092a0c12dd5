// Frame sources: where frames come from (recorded datasets, the synthetic scene, a live camera, DDS).
//
// A source is pulled by one consumer thread. `next()` fills a caller-owned Frame (reused from call
// to call, so the steady state does not allocate) and says whether it produced a frame, skipped a
// bad one (with the reason: the caller counts and reports it, then pulls again), reached the end,
// or failed for good. Sources are named by a URI-like string, e.g. `tum:PATH`, `icl:PATH`,
// `synthetic:PRESET?seed=N`, `openni2:DEVICE_OR_ONI_FILE`; `open_source` throws SourceError with a
// message naming what was wrong (the string, the path, the file and line).
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/base/frame.hpp"

namespace slamadapt::runtime {

/// Thrown when a source cannot be opened (bad string, missing folder, malformed list...).
class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SourceInfo {
  std::string uri;            ///< the string the source was opened with
  std::string description;    ///< one line for logs, e.g. "TUM folder /data/fr1_rpy, 240 frames"
  int width = 0;              ///< image size of the frames it produces
  int height = 0;
  Intrinsics intrinsics;
  double nominal_rate_hz = 30.0;          ///< recorded or sensor rate
  std::optional<std::int64_t> frame_count;  ///< known for recorded data
  bool has_ground_truth = false;
  /// Problems found at open time that did not stop the source (e.g. list lines skipped under
  /// SourceOptions::skip_bad_list_lines), one message each naming the file and line.
  std::vector<std::string> warnings;
  /// The files and folders the source reads (a dataset folder, its ground truth and calibration
  /// files), so that no output is written over or into one (base/path_guard.hpp). Empty for
  /// sources that read none (synthetic, cameras, DDS).
  std::vector<std::string> inputs;
};

/// Running counts a source keeps; read them from the consumer thread (or after the run).
struct SourceCounters {
  std::int64_t delivered = 0;  ///< frames returned with PullStatus::kFrame
  std::int64_t skipped = 0;    ///< bad frames returned as PullStatus::kSkipped
  /// Real-time playback only: frames produced on schedule that the consumer never took (they
  /// were overwritten in the bounded queue, drop-oldest).
  std::int64_t untaken = 0;
  /// Real-time playback only: stamp gaps longer than SourceOptions::max_realtime_gap_s that were
  /// not waited for.
  std::int64_t gaps_skipped = 0;
};

enum class PullStatus {
  kFrame,    ///< `frame` holds the next frame
  kSkipped,  ///< a bad frame was skipped; `reason` says which and why; pull again
  kEnd,      ///< no more frames
  kFailed,   ///< the source failed for good; `reason` says why
};

struct PullResult {
  PullStatus status = PullStatus::kEnd;
  std::string reason;  ///< empty for kFrame; for kEnd, empty or why it ended (a DDS start timeout)
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual const SourceInfo& info() const = 0;
  /// Fills `frame` with the next frame. Blocking is allowed (a live camera waits for its sensor).
  [[nodiscard]] virtual PullResult next(Frame& frame) = 0;
  /// Counters so far. Sources that do not count return zeros.
  [[nodiscard]] virtual SourceCounters counters() const { return {}; }
  /// Asks a next() that is blocked (or the next call) to return kEnd soon, from any thread:
  /// how a Ctrl-C reaches a source that waits (real-time playback of a long gap). Sources whose
  /// next() never waits long need not override it.
  virtual void interrupt() {}
};

}  // namespace slamadapt::runtime
