// Saves frames as a TUM RGB-D folder, so that any source (the synthetic scene, a live camera) can
// be inspected with the usual tools and read back with `tum:FOLDER`.
//
// Layout written: rgb/<t>.png (8-bit RGB; the grey image replicated when the frame has no colour),
// depth/<t>.png (16-bit, metres x 5000 rounded, 0 = no measurement, values above 13.1 m clipped to
// 0), rgb.txt, depth.txt (same stamps, "%.6f"), groundtruth.txt (`t tx ty tz qx qy qz qw`, only
// frames with ground truth) and, when intrinsics are known, calibration.txt (`fx fy cx cy`; the TUM
// source reads it with `tum:FOLDER?calibration=FOLDER/calibration.txt`).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "slamadapt/base/frame.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

class TumWriter {
 public:
  /// Creates `folder` (and rgb/, depth/) and locks it (base/folder_lock.hpp) while it lives. Throws
  /// SourceError when the folder cannot be created, another process writes it, or it already holds
  /// an rgb.txt and `overwrite` is false.
  explicit TumWriter(const std::filesystem::path& folder, bool overwrite = false);
  ~TumWriter();
  TumWriter(const TumWriter&) = delete;
  TumWriter& operator=(const TumWriter&) = delete;

  /// Appends one frame. Throws SourceError when a file cannot be written or the frame's stamp is not
  /// after the previous one (TUM lists are in time order).
  void write(const Frame& frame);
  /// Flushes and closes the lists (also done by the destructor, without throwing).
  void close();

  [[nodiscard]] std::int64_t frames_written() const { return frames_written_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::int64_t frames_written_ = 0;
};

struct RecordResult {
  std::int64_t frames_written = 0;
  std::int64_t frames_skipped = 0;  ///< bad frames the source skipped (see `last_skip_reason`)
  std::string last_skip_reason;
  bool source_failed = false;       ///< the source ended with kFailed (`failure` says why)
  std::string failure;
  bool interrupted = false;  ///< ended by `stop` before the source did
};

/// Pulls up to `max_frames` frames (all when < 0) from `source` into a TUM folder. When `*stop`
/// becomes true (a signal handler may set it) the recording ends after the frame being written,
/// a source that waits is interrupted, and the folder is a whole TUM sequence of what was written:
/// the lists are flushed frame by frame, so even a killed recording names only written images.
[[nodiscard]] RecordResult record_to_tum(FrameSource& source,
                                         const std::filesystem::path& folder,
                                         std::int64_t max_frames = -1,
                                         bool overwrite = false,
                                         const std::atomic<bool>* stop = nullptr);

}  // namespace slamadapt::runtime
