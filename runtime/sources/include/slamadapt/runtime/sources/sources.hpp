// Opening frame sources by name: `open_source("tum:/data/fr1_rpy")`.
//
// A source string is `SCHEME:TARGET[?key=value&key=value...]`:
//   tum:PATH         TUM RGB-D folder (rgb.txt, depth.txt, optional groundtruth.txt)
//   icl:PATH         ICL-NUIM sequence in its TUM-compatible layout (same files, ICL intrinsics)
//   synthetic:PRESET procedural indoor scene, PRESET = handheld | drone | vacuum | alternating
//                    (keys: seed, width, height, frames, noise, rate)
//   openni2:DEVICE_OR_ONI_FILE  live OpenNI2 camera ("openni2:" or "openni2:any" = first device)
//                    or an .oni recording; only when built with libopenni2
//   concat:SRC1,SRC2,...  the sources back to back as one stream, time continuous (each part a
//                    whole source string with its own keys; pacing and max_frames are the stream's)
// Keys common to every scheme override the matching SourceOptions field: `playback=fast|realtime`,
// `speed=X`, `intrinsics=auto|tum|freiburg1|freiburg2|freiburg3|icl`, `undistort=0|1`,
// `colour=0|1`, `max_frames=N`; datasets also take their camera's own calibration: `fx=..&fy=..&
// cx=..&cy=..` or `calibration=FILE` (the calibration.txt that `record` writes) and
// `depth_scale=UNITS_PER_METRE`. A plain folder (no scheme) is read as `tum:FOLDER`. Every number is
// read by parse_number (slamadapt/base/parse_number.hpp). An unknown scheme or key, a bad value, or a missing path throws
// SourceError naming the string and what is wrong. See docs/sources.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "slamadapt/base/frame.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

/// How recorded data is delivered.
enum class PlaybackMode {
  /// Each next() reads the next frame: the consumer sets the pace, nothing is ever dropped.
  kAsFastAsConsumed,
  /// A producer thread delivers frames at the recorded timestamps (scaled by `speed`) into a
  /// bounded queue whether or not the consumer is ready; when the queue is full the oldest frame is
  /// dropped and counted as untaken (SourceCounters::untaken). This is how a live camera behaves.
  kRealTime,
};

/// Camera intrinsics to attach to dataset frames (640x480 values; scaled to the image size).
enum class IntrinsicsPreset {
  kAuto,            ///< per scheme: tum -> kTumRecommended, icl -> kIclNuim
  kTumRecommended,  ///< 525, 525, 319.5, 239.5, no distortion (TUM's advice for all sequences)
  kFreiburg1,       ///< factory calibration 517.3, 516.5, 318.6, 255.3 + distortion
  kFreiburg2,       ///< 520.9, 521.0, 325.1, 249.7 + distortion
  kFreiburg3,       ///< 535.4, 539.2, 320.1, 247.6, no distortion (already undistorted by TUM)
  kIclNuim,         ///< 481.20, 480.00 (ICL-NUIM states -480.00; see docs/sources.md), 319.5, 239.5
};

/// Pinhole intrinsics plus Brown-Conrady distortion (OpenCV order k1, k2, p1, p2, k3).
struct Calibration {
  Intrinsics intrinsics;
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
  [[nodiscard]] bool has_distortion() const {
    return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0 || k3 != 0.0;
  }
};

/// The 640x480 calibration of a preset. kAuto is not a calibration: it throws std::invalid_argument.
[[nodiscard]] Calibration calibration_of(IntrinsicsPreset preset);

/// Parses "tum", "freiburg1" (or "fr1"), ..., "icl", "auto"; nullopt when unknown.
[[nodiscard]] std::optional<IntrinsicsPreset> parse_intrinsics_preset(std::string_view name);

struct SourceOptions {
  /// As fast as consumed (default) or real time at the recorded rate.
  PlaybackMode playback = PlaybackMode::kAsFastAsConsumed;
  /// Real time only: playback speed factor (2 = twice the recorded rate). Must be > 0.
  double speed = 1.0;
  /// Real time only: a stamp step longer than this (seconds of stream time, > 0) is not waited
  /// for: the frame is delivered at once, the schedule restarts from it, and the gap is counted
  /// (SourceCounters::gaps_skipped). A stamp that is not finite is never waited for either.
  double max_realtime_gap_s = 10.0;
  /// Real time only: capacity of the bounded queue between producer and consumer (>= 1). A live
  /// camera driver typically buffers 1-4 frames.
  std::size_t queue_capacity = 2;

  /// Datasets: intrinsics attached to frames.
  IntrinsicsPreset intrinsics = IntrinsicsPreset::kAuto;
  /// Datasets: the camera's own pinhole intrinsics at the images' size (keys `fx`, `fy`, `cx`, `cy`
  /// together, or `calibration=FILE`), replacing the preset and its distortion. Unset: the preset.
  std::optional<Intrinsics> pinhole;
  /// Datasets: depth image units per metre (TUM and ICL-NUIM 5000; RealSense, Kinect v2 and
  /// 7-Scenes 1000), > 0. Key `depth_scale`.
  double depth_scale = 5000.0;
  /// Datasets: a TUM trajectory file to use as the ground truth instead of the folder's
  /// groundtruth.txt (key `groundtruth`; a missing file is an error). Empty: groundtruth.txt.
  std::string groundtruth_file;
  /// Datasets: the calibration=FILE the pinhole came from (empty: none), for SourceInfo::inputs.
  std::string calibration_file;
  /// Datasets: undistort colour (and the intensity made from it) with the preset's distortion,
  /// keeping the preset's pinhole matrix. No effect for presets without distortion.
  bool undistort = false;
  /// With `undistort`: also remap depth (nearest neighbour, so no depth is invented at edges).
  /// Off by default: TUM depth is registered to the colour image as recorded.
  bool undistort_depth = false;
  /// Datasets: largest |t_rgb - t_depth| (and |t_rgb - t_gt|) for an association, seconds, as
  /// TUM's associate.py --max_difference.
  double max_difference_s = 0.02;
  /// Fill Frame::colour (intensity is always filled). Off saves a copy per frame.
  bool load_colour = true;
  /// Datasets: a malformed line or a timestamp out of order in a list is an open-time error
  /// (false, default) or is skipped, counted and reported in SourceInfo::warnings (true).
  bool skip_bad_list_lines = false;
  /// Stop after this many frames (all when unset).
  std::optional<std::int64_t> max_frames;

  /// Throws std::invalid_argument naming the first field that is out of range.
  void validate() const;
};

/// Opens the source named by `uri` (see the top of this file). Throws SourceError with a message
/// naming the string, the path or the file and line that is wrong.
[[nodiscard]] std::unique_ptr<FrameSource> open_source(std::string_view uri,
                                                       const SourceOptions& options = {});

/// Opens a scheme that another library provides (slamadapt::dds provides `dds:`). `target` is the
/// part after the colon without the query; `params` holds the scheme's own keys (the opener erases
/// those it uses; any left is reported as unknown by open_source).
using SchemeOpener = std::unique_ptr<FrameSource> (*)(const std::string& uri,
                                                      const std::string& target,
                                                      std::map<std::string, std::string>& params);

/// Makes open_source dispatch `scheme` to `opener` (replacing an earlier one). Thread-safe. A
/// library registers its schemes when it is loaded; see runtime/dds/src/dds_source.cpp.
void register_source_scheme(std::string scheme, SchemeOpener opener);

/// Wraps any source in real-time playback (what open_source does for playback=realtime).
/// `options.speed` and `options.queue_capacity` apply.
[[nodiscard]] std::unique_ptr<FrameSource> make_realtime(std::unique_ptr<FrameSource> inner,
                                                         const SourceOptions& options);

/// Reads a calibration file: the first line that is not empty or a `#` comment holds
/// `fx fy cx cy` (pixels) and optionally the depth scale (units per metre), as `record` writes it.
/// Throws SourceError naming the file, the line and the field that is wrong.
struct CalibrationFile {
  Intrinsics pinhole;
  std::optional<double> depth_scale;
};
[[nodiscard]] CalibrationFile read_calibration_file(const std::string& path);

/// True when this build can open `openni2:` sources (libopenni2 was found at configure time).
[[nodiscard]] bool openni2_supported();

/// The source string `slamadapt run` uses when given none (the demo: 20 s of alternating slow and
/// fast motion, with the shipped kinfu-synthetic-alternating.yaml; docs/runtime.md).
inline constexpr std::string_view kDefaultSourceUri = "synthetic:alternating?frames=600";

}  // namespace slamadapt::runtime
