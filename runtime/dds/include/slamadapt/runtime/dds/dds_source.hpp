// Frames from DDS and back: a FrameSource that reads ROS 2 sensor_msgs/Image colour and depth
// topics (as a ROS 2 camera driver publishes them) and pairs them by stamp, and a publisher that
// republishes the frames the runtime kept, so that slamadapt can sit between a camera driver and a
// SLAM node in a ROS 2 graph.
//
// Encodings: colour rgb8, bgr8 or mono8; depth 16UC1 (millimetres, 0 = no measurement) or 32FC1
// (metres, 0 or NaN = no measurement); is_bigendian is honoured for 16UC1. A colour image and a
// depth image form a frame when their header stamps differ by at most `max_difference_s`; images
// that find no partner are dropped (counted). Intrinsics come from the driver's
// sensor_msgs/CameraInfo (`camera_info_topic`, its K matrix; the latest one is used, and its size
// must be the images'); until one has arrived, frames are refused (the first refusal is a
// kSkipped with the reason, later ones are counted). Given intrinsics (URI keys fx, fy, cx, cy,
// or use_camera_info = false) are used instead, without a CameraInfo topic.
//
// URI form (for open_source once registered as the `dds:` scheme):
//   dds:DOMAIN?colour_topic=rt/camera/color/image_raw&depth=rt/camera/aligned_depth_to_color/image_raw
//              &camera_info=rt/camera/color/camera_info&config=FILE&max_difference=0.005
//              &idle_timeout=5&start_timeout=30   (or &fx=..&fy=..&cx=..&cy=.. instead of camera_info)
// Timeouts: before the first image arrives, next() waits up to `start_timeout_s` (a camera driver
// may start after slamadapt); once images have come, it ends the stream after `idle_timeout_s`
// without a complete frame.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "slamadapt/runtime/dds/dds.hpp"
#include "slamadapt/base/frame.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

struct DdsSourceOptions {
  DdsOptions dds;
  std::string colour_topic = "rt/camera/color/image_raw";
  /// Depth registered to colour (a Frame's depth image lies on the colour camera's pixel grid):
  /// the aligned topic of the RealSense ROS 2 driver (align_depth.enable), not its raw
  /// depth/image_rect_raw.
  std::string depth_topic = "rt/camera/aligned_depth_to_color/image_raw";
  std::string camera_info_topic = "rt/camera/color/camera_info";
  /// true: intrinsics from camera_info_topic (frames refused until one arrives); false: `intrinsics`.
  bool use_camera_info = true;
  Intrinsics intrinsics;
  /// Largest |stamp_colour - stamp_depth| of a pair, seconds (>= 0).
  double max_difference_s = 0.005;
  /// next() returns kEnd after this long without a complete frame once images have arrived
  /// (seconds; 0 = wait forever).
  double idle_timeout_s = 5.0;
  /// Before the first image of either topic: how long next() waits for one (seconds; 0 = forever).
  double start_timeout_s = 30.0;
  /// Unpaired images kept per topic while waiting for a partner (>= 1).
  std::size_t pending_per_topic = 8;
  /// Frame::colour is filled for rgb8/bgr8 input when true.
  bool load_colour = true;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Counters of a DDS frame source (for logs and tests).
struct DdsSourceCounters {
  std::uint64_t colour_images = 0;
  std::uint64_t depth_images = 0;
  std::uint64_t frames = 0;             ///< pairs delivered
  std::uint64_t unpaired_dropped = 0;   ///< images that never found a partner
  std::uint64_t invalid_images = 0;     ///< bad encoding or size (reported by next() as kSkipped)
  std::uint64_t camera_infos = 0;       ///< CameraInfo samples taken (valid or not)
  std::uint64_t refused_no_camera_info = 0;  ///< pairs refused: no CameraInfo yet
};

/// Opens the source (participant, readers). Throws DdsError / std::invalid_argument.
[[nodiscard]] std::unique_ptr<FrameSource> make_dds_source(const DdsSourceOptions& options);

/// Counters of a source made by make_dds_source (nullptr for any other source).
[[nodiscard]] const DdsSourceCounters* dds_source_counters(const FrameSource& source);

/// Writers the source's colour and depth readers have matched now (DDS subscription-matched
/// status): data from a writer is accepted only once it is matched here.
struct DdsSourcePublishers {
  std::uint32_t colour = 0, depth = 0;
};
/// std::nullopt for a source not made by make_dds_source.
[[nodiscard]] std::optional<DdsSourcePublishers> dds_source_publishers(const FrameSource& source);

/// The `dds:` scheme for open_source: `target` is the domain id, `params` the URI's keys (keys it
/// uses are erased; a key it does not know throws SourceError naming it).
[[nodiscard]] std::unique_ptr<FrameSource> open_dds_source(const std::string& uri,
                                                           const std::string& target,
                                                           std::map<std::string, std::string>& params);

/// Registers open_dds_source as open_source's `dds:` scheme. Done when this library is loaded;
/// call it only if your program links slamadapt::dds without using any other symbol of it.
void register_dds_source_scheme();

struct DdsFramePublisherOptions {
  DdsOptions dds;
  /// Topics of the republished kept frames (empty: rt/<ns>/slamadapt/kept/image_color and
  /// rt/<ns>/slamadapt/kept/image_depth). Colour is rgb8 (mono8 when a frame has no colour),
  /// depth 32FC1 metres. Best-effort, keep-last 2 (ROS 2 sensor data).
  std::string colour_topic;
  std::string depth_topic;
  std::string frame_id = "camera";
};

/// Republishes kept frames. publish() is called by the thread that owns the SLAM side, once per
/// kept frame; it serialises into buffers reused from call to call.
class DdsFramePublisher {
 public:
  explicit DdsFramePublisher(DdsFramePublisherOptions options);
  DdsFramePublisher(const DdsFramePublisher&) = delete;
  DdsFramePublisher& operator=(const DdsFramePublisher&) = delete;
  ~DdsFramePublisher();
  /// Writes colour (or intensity) and depth with the frame's stamp. Returns false when a write
  /// failed (counted by the caller; never throws on the frame path).
  bool publish(const Frame& frame) noexcept;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamadapt::runtime
