// OpenNI2 live camera (PrimeSense / Asus Xtion / Kinect-v1 class) and .oni recording playback.
// Compiled with the device code when CMake found libopenni2 (SLAMADAPT_HAVE_OPENNI2); otherwise
// `openni2:` is a clear error.
#include <cmath>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "source_factories.hpp"

#ifdef SLAMADAPT_HAVE_OPENNI2
#include <OpenNI.h>
#endif

namespace slamadapt::runtime::detail {

#ifdef SLAMADAPT_HAVE_OPENNI2
namespace {

std::string openni_error() { return openni::OpenNI::getExtendedError(); }

// OpenNI2 is process-global: initialise once, never shut down while streams may exist.
void initialise_openni(const std::string& uri) {
  static std::once_flag once;
  static openni::Status status = openni::STATUS_OK;
  static std::string error;
  std::call_once(once, [] {
    status = openni::OpenNI::initialize();
    if (status != openni::STATUS_OK) error = openni_error();
  });
  if (status != openni::STATUS_OK) throw SourceError(uri + ": OpenNI2 failed to initialise: " + error);
}

class OpenNi2Source final : public FrameSource {
 public:
  OpenNi2Source(const std::string& uri, const std::string& target, const SourceOptions& options)
      : options_(options) {
    initialise_openni(uri);
    const bool any = target.empty() || target == "any";
    if (!any && target.size() > 4 && target.substr(target.size() - 4) == ".oni") {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(target, ec)) {
        throw SourceError(uri + ": recording " + target + " does not exist or is not a file");
      }
    }
    if (device_.open(any ? openni::ANY_DEVICE : target.c_str()) != openni::STATUS_OK) {
      throw SourceError(uri + ": cannot open " + (any ? std::string("any OpenNI2 device") : "'" + target + "'") +
                        ": " + openni_error() + (any ? " (is a camera plugged in and its driver installed?)" : ""));
    }
    is_file_ = device_.isFile();
    if (depth_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
      throw SourceError(uri + ": device has no depth stream: " + openni_error());
    }
    has_colour_ = device_.hasSensor(openni::SENSOR_COLOR) && colour_.create(device_, openni::SENSOR_COLOR) == openni::STATUS_OK;
    if (!is_file_) {
      openni::VideoMode mode = depth_.getVideoMode();
      mode.setResolution(640, 480);
      mode.setFps(30);
      mode.setPixelFormat(openni::PIXEL_FORMAT_DEPTH_1_MM);
      (void)depth_.setVideoMode(mode);
      if (has_colour_) {
        openni::VideoMode cmode = colour_.getVideoMode();
        cmode.setResolution(640, 480);
        cmode.setFps(30);
        cmode.setPixelFormat(openni::PIXEL_FORMAT_RGB888);
        (void)colour_.setVideoMode(cmode);
        if (device_.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR)) {
          (void)device_.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
        }
        (void)device_.setDepthColorSyncEnabled(true);
      }
    } else if (openni::PlaybackControl* playback = device_.getPlaybackControl()) {
      (void)playback->setRepeatEnabled(false);
      (void)playback->setSpeed(-1.0f);  // manual: a frame per read, as fast as consumed
      info_.frame_count = playback->getNumberOfFrames(depth_);
    }
    if (depth_.start() != openni::STATUS_OK) throw SourceError(uri + ": cannot start depth stream: " + openni_error());
    if (has_colour_ && colour_.start() != openni::STATUS_OK) {
      throw SourceError(uri + ": cannot start colour stream: " + openni_error());
    }
    const openni::VideoMode mode = depth_.getVideoMode();
    info_.uri = uri;
    info_.width = mode.getResolutionX();
    info_.height = mode.getResolutionY();
    info_.nominal_rate_hz = mode.getFps() > 0 ? mode.getFps() : 30.0;
    const double hfov = depth_.getHorizontalFieldOfView(), vfov = depth_.getVerticalFieldOfView();
    info_.intrinsics.fx = hfov > 0 ? 0.5 * info_.width / std::tan(0.5 * hfov) : 525.0 * info_.width / 640.0;
    info_.intrinsics.fy = vfov > 0 ? 0.5 * info_.height / std::tan(0.5 * vfov) : info_.intrinsics.fx;
    info_.intrinsics.cx = (info_.width - 1) / 2.0;
    info_.intrinsics.cy = (info_.height - 1) / 2.0;
    std::ostringstream d;
    d << "OpenNI2 " << (is_file_ ? "recording " : "device ") << device_.getDeviceInfo().getName() << " ("
      << (any ? "first device" : target) << "), " << info_.width << "x" << info_.height
      << (has_colour_ ? " RGB-D" : " depth only");
    info_.description = d.str();
  }

  ~OpenNi2Source() override {
    depth_.stop();
    if (has_colour_) colour_.stop();
    depth_.destroy();
    if (has_colour_) colour_.destroy();
    device_.close();
  }

  const SourceInfo& info() const override { return info_; }
  SourceCounters counters() const override { return counters_; }

  PullResult next(Frame& frame) override {
    if (options_.max_frames && index_ >= *options_.max_frames) return {PullStatus::kEnd, {}};
    if (info_.frame_count && index_ >= *info_.frame_count) return {PullStatus::kEnd, {}};
    openni::VideoStream* stream = &depth_;
    int ready = -1;
    if (openni::OpenNI::waitForAnyStream(&stream, 1, &ready, kTimeoutMs) != openni::STATUS_OK) {
      if (is_file_) return {PullStatus::kEnd, {}};
      return {PullStatus::kFailed, info_.uri + ": no depth frame within " + std::to_string(kTimeoutMs) +
                                       " ms (device unplugged?): " + openni_error()};
    }
    if (depth_.readFrame(&depth_frame_) != openni::STATUS_OK || !depth_frame_.isValid()) {
      ++counters_.skipped;
      return {PullStatus::kSkipped, info_.uri + ": bad depth frame: " + openni_error()};
    }
    if (has_colour_ && (colour_.readFrame(&colour_frame_) != openni::STATUS_OK || !colour_frame_.isValid())) {
      ++counters_.skipped;
      return {PullStatus::kSkipped, info_.uri + ": bad colour frame: " + openni_error()};
    }
    const int w = depth_frame_.getWidth(), h = depth_frame_.getHeight();
    const openni::PixelFormat format = depth_frame_.getVideoMode().getPixelFormat();
    const float scale = format == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4f : 1e-3f;
    if (format != openni::PIXEL_FORMAT_DEPTH_1_MM && format != openni::PIXEL_FORMAT_DEPTH_100_UM) {
      ++counters_.skipped;
      return {PullStatus::kSkipped, info_.uri + ": depth pixel format " + std::to_string(int(format)) + " not supported"};
    }
    frame.depth_m.resize(w, h);
    frame.intensity.resize(w, h);
    const auto* d = static_cast<const std::uint16_t*>(depth_frame_.getData());
    const int stride_d = depth_frame_.getStrideInBytes() / 2;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) frame.depth_m(x, y) = float(d[y * stride_d + x]) * scale;
    }
    const bool colour_ok = has_colour_ && colour_frame_.getWidth() == w && colour_frame_.getHeight() == h &&
                           colour_frame_.getVideoMode().getPixelFormat() == openni::PIXEL_FORMAT_RGB888;
    if (colour_ok) {
      const auto* c = static_cast<const std::uint8_t*>(colour_frame_.getData());
      const int stride_c = colour_frame_.getStrideInBytes();
      if (options_.load_colour) frame.colour.resize(w, h); else frame.colour.resize(0, 0);
      for (int y = 0; y < h; ++y) {
        const std::uint8_t* row = c + y * stride_c;
        for (int x = 0; x < w; ++x) {
          const std::uint8_t r = row[3 * x], g = row[3 * x + 1], b = row[3 * x + 2];
          frame.intensity(x, y) = std::uint8_t((r * 9798 + g * 19235 + b * 3735 + (1 << 14)) >> 15);
          if (options_.load_colour) frame.colour(x, y) = Rgb8{r, g, b};
        }
      }
    } else {
      frame.colour.resize(0, 0);
      std::fill(frame.intensity.pixels.begin(), frame.intensity.pixels.end(), std::uint8_t(0));
    }
    frame.t_s = double(depth_frame_.getTimestamp()) * 1e-6;
    frame.index = index_++;
    frame.intrinsics = info_.intrinsics.scaled(double(w) / info_.width);
    frame.T_world_cam_gt.reset();
    ++counters_.delivered;
    return {PullStatus::kFrame, {}};
  }

 private:
  static constexpr int kTimeoutMs = 2000;
  SourceOptions options_;
  SourceInfo info_;
  SourceCounters counters_;
  openni::Device device_;
  openni::VideoStream depth_, colour_;
  openni::VideoFrameRef depth_frame_, colour_frame_;
  bool has_colour_ = false;
  bool is_file_ = false;
  std::int64_t index_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_openni2(const std::string& uri, const std::string& target,
                                          const SourceOptions& options) {
  return std::make_unique<OpenNi2Source>(uri, target, options);
}

#else

std::unique_ptr<FrameSource> open_openni2(const std::string& uri, const std::string&, const SourceOptions&) {
  throw SourceError(uri + ": this slamadapt was built without OpenNI2 (install libopenni2-dev and reconfigure)");
}

#endif

}  // namespace slamadapt::runtime::detail

namespace slamadapt::runtime {

bool openni2_supported() {
#ifdef SLAMADAPT_HAVE_OPENNI2
  return true;
#else
  return false;
#endif
}

}  // namespace slamadapt::runtime
