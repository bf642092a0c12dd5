// DDS frame source and kept-frame publisher (see dds_source.hpp).
#include "slamadapt/runtime/dds/dds_source.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <optional>
#include <stdexcept>
#include <vector>

#include "dds_core.hpp"
#include "dds_mapping.hpp"
#include "slamadapt/base/parse_number.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime {

using namespace dds_detail;

void DdsSourceOptions::validate() const {
  dds.validate();
  for (const auto* t : {&colour_topic, &depth_topic}) {
    if (t->empty()) throw std::invalid_argument("dds source: colour and depth topics must be set");
  }
  if (use_camera_info && camera_info_topic.empty()) {
    throw std::invalid_argument("dds source: camera_info topic must be set (or give fx, fy, cx, cy)");
  }
  if (!(max_difference_s >= 0.0)) {
    throw std::invalid_argument("dds source: max_difference must be >= 0 seconds");
  }
  if (!(idle_timeout_s >= 0.0)) throw std::invalid_argument("dds source: idle_timeout must be >= 0");
  if (!(start_timeout_s >= 0.0)) throw std::invalid_argument("dds source: start_timeout must be >= 0");
  if (pending_per_topic < 1) throw std::invalid_argument("dds source: pending_per_topic must be >= 1");
  if (!(intrinsics.fx > 0.0 && intrinsics.fy > 0.0)) {
    throw std::invalid_argument("dds source: fx and fy must be > 0");
  }
}

namespace {

/// One received image, copied out of the DDS sample into a buffer reused from image to image.
struct Pending {
  double t_s = 0.0;
  std::uint32_t width = 0, height = 0, step = 0;
  bool big_endian = false;
  char encoding[16] = {};
  std::vector<std::uint8_t> data;
};

bool encoding_is(const Pending& p, const char* e) { return std::strcmp(p.encoding, e) == 0; }

std::uint8_t grey_bt601(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  // OpenCV's COLOR_RGB2GRAY fixed-point weights (0.299, 0.587, 0.114) with rounding.
  return static_cast<std::uint8_t>((r * 4899u + g * 9617u + b * 1868u + 8192u) >> 14);
}

/// Fills frame.intensity (and frame.colour when `want_colour`) from a validated rgb8, bgr8 or
/// mono8 image of w x h pixels; both are already sized.
inline void copy_colour_rows(const Pending& c, int w, int h, int channels, bool want_colour,
                             Frame& frame) {
  const bool bgr = encoding_is(c, "bgr8");
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = c.data.data() + std::size_t(y) * c.step;
    std::uint8_t* grey = frame.intensity.row(y);
    if (channels == 1) {
      std::memcpy(grey, src, std::size_t(w));
      continue;
    }
    Rgb8* colour = want_colour ? frame.colour.row(y) : nullptr;
    for (int x = 0; x < w; ++x) {
      const std::uint8_t a = src[3 * x], b = src[3 * x + 1], cc = src[3 * x + 2];
      const std::uint8_t r = bgr ? cc : a, g = b, bl = bgr ? a : cc;
      grey[x] = grey_bt601(r, g, bl);
      if (colour != nullptr) colour[x] = Rgb8{r, g, bl};
    }
  }
}

/// Fills frame.depth_m (already sized) from a validated 16UC1/mono16 (`mm`, millimetres) or
/// 32FC1 (metres) image of w x h pixels.
inline void copy_depth_rows(const Pending& d, int w, int h, bool mm, Frame& frame) {
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = d.data.data() + std::size_t(y) * d.step;
    float* out = frame.depth_m.row(y);
    for (int x = 0; x < w; ++x) {
      if (mm) {
        const std::uint16_t v = d.big_endian ? std::uint16_t((src[2 * x] << 8) | src[2 * x + 1])
                                             : std::uint16_t(src[2 * x] | (src[2 * x + 1] << 8));
        out[x] = float(v) * 0.001f;
      } else {
        std::memcpy(&out[x], src + 4 * x, 4);
      }
    }
  }
}

class DdsFrameSource final : public FrameSource {
 public:
  explicit DdsFrameSource(const DdsSourceOptions& options)
      : options_((options.validate(), options)), participant_(options_.dds) {
    info_.uri = "dds:" + std::to_string(options_.dds.domain_id);
    info_.description = "DDS images " + options_.colour_topic + " + " + options_.depth_topic +
                        " on domain " + std::to_string(options_.dds.domain_id) +
                        (options_.use_camera_info ? ", intrinsics from " + options_.camera_info_topic
                                                  : std::string(", intrinsics given"));
    intrinsics_ = options_.intrinsics;
    // The image size (and with CameraInfo the intrinsics) is known at the first image only:
    // width and height 0 say so, and the runtime checks the profiles' camera at the first frame.
    info_.intrinsics = options_.intrinsics;
    waitset_ = make_entity(dds_create_waitset(participant_.get()), "dds_create_waitset");
    open(colour_, options_.colour_topic, 1);
    open(depth_, options_.depth_topic, 2);
    if (options_.use_camera_info) {
      Qos q;
      set_sensor_reader_qos(q, 1);
      camera_info_topic_ = create_topic(participant_, &sensor_msgs_msg_dds__CameraInfo__desc,
                                        options_.camera_info_topic);
      camera_info_reader_ = make_entity(
          dds_create_reader(participant_.get(), camera_info_topic_.get(), q.get(), nullptr),
          "dds_create_reader(" + options_.camera_info_topic + ")");
    }
  }

  const SourceInfo& info() const override { return info_; }

  /// A stop (Ctrl-C, SIGTERM) ends a next() that waits for a camera within one 50 ms wait,
  /// whatever the start and idle timeouts (infinite included).
  void interrupt() override { interrupted_.store(true); }

  PullResult next(Frame& frame) override {
    const auto start = std::chrono::steady_clock::now();
    while (true) {
      if (interrupted_.load()) return {PullStatus::kEnd, {}};
      if (!skip_reason_.empty()) {
        PullResult r{PullStatus::kSkipped, skip_reason_};
        skip_reason_.clear();
        return r;
      }
      if (try_pair(frame)) return {PullStatus::kFrame, {}};
      if (!skip_reason_.empty()) continue;
      // Before the first image the start timeout runs from the call; after it, the idle timeout
      // runs from the later of the call and the first image.
      const auto now = std::chrono::steady_clock::now();
      const bool started = counters_.colour_images + counters_.depth_images > 0;
      if (started && !first_image_at_) first_image_at_ = now;
      const auto since = started ? std::max(start, *first_image_at_) : start;
      const double waited = std::chrono::duration<double>(now - since).count();
      const double limit = started ? options_.idle_timeout_s : options_.start_timeout_s;
      if (limit > 0.0 && waited >= limit) {
        if (started) return {PullStatus::kEnd, {}};
        const DdsSourcePublishers p = publishers();
        return {PullStatus::kEnd, "no image on " + options_.colour_topic + " or " +
                                      options_.depth_topic + " within start_timeout (" +
                                      format_number(options_.start_timeout_s) +
                                      " s; publishers matched: colour " + std::to_string(p.colour) +
                                      ", depth " + std::to_string(p.depth) + ")"};
      }
      dds_attach_t triggered[2];
      dds_waitset_wait(waitset_.get(), triggered, 2, DDS_MSECS(50));
      take(colour_, counters_.colour_images);
      take(depth_, counters_.depth_images);
      take_camera_info();
    }
  }

  SourceCounters counters() const override {
    SourceCounters c;
    c.delivered = std::int64_t(counters_.frames);
    c.skipped = std::int64_t(counters_.invalid_images + counters_.refused_no_camera_info);
    c.untaken = std::int64_t(counters_.unpaired_dropped);
    return c;
  }
  const DdsSourceCounters& dds_counters() const { return counters_; }
  DdsSourcePublishers publishers() const {
    return {matched_writers(colour_), matched_writers(depth_)};
  }

 private:
  struct Stream {
    Entity topic, reader, condition;
    std::deque<Pending> pending;
    std::vector<Pending> spare;  ///< recycled buffers
  };

  static std::uint32_t matched_writers(const Stream& s) {
    dds_subscription_matched_status_t m{};
    return dds_get_subscription_matched_status(s.reader.get(), &m) == DDS_RETCODE_OK ? m.current_count
                                                                                      : 0;
  }

  void open(Stream& s, const std::string& name, dds_attach_t tag) {
    Qos q;
    set_sensor_reader_qos(q, int(options_.pending_per_topic));
    s.topic = create_topic(participant_, &sensor_msgs_msg_dds__Image__desc, name);
    s.reader = make_entity(dds_create_reader(participant_.get(), s.topic.get(), q.get(), nullptr),
                           "dds_create_reader(" + name + ")");
    s.condition = make_entity(dds_create_readcondition(s.reader.get(), DDS_ANY_STATE),
                              "dds_create_readcondition(" + name + ")");
    check(dds_waitset_attach(waitset_.get(), s.condition.get(), tag), "dds_waitset_attach(" + name + ")");
  }

  void take(Stream& s, std::uint64_t& count) {
    void* samples[4] = {};
    dds_sample_info_t infos[4];
    while (true) {
      const dds_return_t n = dds_take(s.reader.get(), samples, infos, 4, 4);
      if (n <= 0) return;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& img = *static_cast<const ImageSample*>(samples[i]);
        ++count;
        if (s.pending.size() >= options_.pending_per_topic) {
          s.spare.push_back(std::move(s.pending.front()));
          s.pending.pop_front();
          ++counters_.unpaired_dropped;
        }
        Pending p;
        if (!s.spare.empty()) {
          p = std::move(s.spare.back());
          s.spare.pop_back();
        }
        p.t_s = stamp_seconds(img.header.stamp.sec, img.header.stamp.nanosec);
        p.width = img.width;
        p.height = img.height;
        p.step = img.step;
        p.big_endian = img.is_bigendian != 0;
        std::snprintf(p.encoding, sizeof p.encoding, "%s", img.encoding ? img.encoding : "");
        p.data.assign(img.data._buffer, img.data._buffer + img.data._length);
        s.pending.push_back(std::move(p));
      }
      dds_return_loan(s.reader.get(), samples, n);
    }
  }

  /// The latest valid CameraInfo's K (fx = k[0], cx = k[2], fy = k[4], cy = k[5]) and size.
  void take_camera_info() {
    if (!camera_info_reader_) return;
    void* samples[2] = {};
    dds_sample_info_t infos[2];
    while (true) {
      const dds_return_t n = dds_take(camera_info_reader_.get(), samples, infos, 2, 2);
      if (n <= 0) return;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& ci = *static_cast<const CameraInfoSample*>(samples[i]);
        ++counters_.camera_infos;
        const double fx = ci.k[0], fy = ci.k[4], cx = ci.k[2], cy = ci.k[5];
        if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy) &&
              fx > 0.0 && fy > 0.0)) {
          if (!bad_camera_info_said_) {  // once: a driver publishes it with every frame
            bad_camera_info_said_ = true;
            skip_reason_ = "sensor_msgs/CameraInfo on " + options_.camera_info_topic +
                           ": K must have finite fx = k[0] > 0 and fy = k[4] > 0 (ignored)";
          }
          continue;
        }
        intrinsics_ = {fx, fy, cx, cy};
        camera_info_width_ = ci.width;
        camera_info_height_ = ci.height;
        have_camera_info_ = true;
      }
      dds_return_loan(camera_info_reader_.get(), samples, n);
    }
  }

  /// Pairs the oldest colour image with a depth image within max_difference_s; drops images
  /// older than any possible partner.
  bool try_pair(Frame& frame) {
    auto& cq = colour_.pending;
    auto& dq = depth_.pending;
    while (!cq.empty() && !dq.empty()) {
      const double dt = cq.front().t_s - dq.front().t_s;
      if (std::abs(dt) <= options_.max_difference_s) {
        if (options_.use_camera_info && !have_camera_info_) {
          recycle(colour_);
          recycle(depth_);
          ++counters_.refused_no_camera_info;
          if (counters_.refused_no_camera_info > 1) continue;  // said once
          return fail("no sensor_msgs/CameraInfo on " + options_.camera_info_topic +
                      " yet: frames are refused until one arrives (or give fx, fy, cx, cy)");
        }
        const bool ok = convert(cq.front(), dq.front(), frame);
        recycle(colour_);
        recycle(depth_);
        if (ok) {
          ++counters_.frames;
          return true;
        }
        ++counters_.invalid_images;
        return false;  // skip_reason_ set
      }
      ++counters_.unpaired_dropped;
      recycle(dt < 0.0 ? colour_ : depth_);  // the older one can no longer be paired
    }
    return false;
  }

  static void recycle(Stream& s) {
    s.spare.push_back(std::move(s.pending.front()));
    s.pending.pop_front();
  }

  bool fail(const std::string& why) {
    skip_reason_ = why;
    return false;
  }

  bool convert(const Pending& c, const Pending& d, Frame& frame) {
    const int w = int(c.width), h = int(c.height);
    if (w <= 0 || h <= 0) return fail("colour image " + options_.colour_topic + " is empty");
    if (d.width != c.width || d.height != c.height) {
      return fail("colour " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                  " and depth " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                  " differ in size (depth must be registered to colour)");
    }
    int channels = 0;
    if (encoding_is(c, "rgb8") || encoding_is(c, "bgr8")) {
      channels = 3;
    } else if (encoding_is(c, "mono8")) {
      channels = 1;
    } else {
      return fail("colour encoding '" + std::string(c.encoding) + "' (want rgb8, bgr8 or mono8)");
    }
    if (c.step < c.width * std::uint32_t(channels) || c.data.size() < std::size_t(c.step) * c.height) {
      return fail("colour image: step " + std::to_string(c.step) + " / data size " +
                  std::to_string(c.data.size()) + " too small for " + std::to_string(w) + "x" +
                  std::to_string(h) + " " + c.encoding);
    }
    const bool mm = encoding_is(d, "16UC1") || encoding_is(d, "mono16");
    const bool metres = encoding_is(d, "32FC1");
    if (!mm && !metres) {
      return fail("depth encoding '" + std::string(d.encoding) + "' (want 16UC1 mm or 32FC1 m)");
    }
    const std::uint32_t bpp = mm ? 2 : 4;
    if (d.step < d.width * bpp || d.data.size() < std::size_t(d.step) * d.height) {
      return fail("depth image: step " + std::to_string(d.step) + " / data size " +
                  std::to_string(d.data.size()) + " too small for " + std::to_string(w) + "x" +
                  std::to_string(h) + " " + d.encoding);
    }
    frame.t_s = c.t_s;
    frame.index = std::int64_t(counters_.frames);
    if (options_.use_camera_info && camera_info_width_ != 0 &&
        (camera_info_width_ != c.width || camera_info_height_ != c.height)) {
      return fail("CameraInfo on " + options_.camera_info_topic + " is for " +
                  std::to_string(camera_info_width_) + "x" + std::to_string(camera_info_height_) +
                  ", the images are " + std::to_string(w) + "x" + std::to_string(h));
    }
    frame.intrinsics = intrinsics_;
    frame.T_world_cam_gt.reset();
    frame.intensity.resize(w, h);
    const bool want_colour = options_.load_colour && channels == 3;
    if (want_colour) {
      frame.colour.resize(w, h);
    } else {
      frame.colour.resize(0, 0);
    }
    copy_colour_rows(c, w, h, channels, want_colour, frame);
    frame.depth_m.resize(w, h);
    copy_depth_rows(d, w, h, mm, frame);
    return true;
  }

  DdsSourceOptions options_;
  Participant participant_;
  Entity waitset_;
  Stream colour_, depth_;
  Entity camera_info_topic_, camera_info_reader_;
  Intrinsics intrinsics_;  ///< in effect: given, or the latest CameraInfo's
  std::uint32_t camera_info_width_ = 0, camera_info_height_ = 0;
  bool have_camera_info_ = false;
  bool bad_camera_info_said_ = false;
  std::optional<std::chrono::steady_clock::time_point> first_image_at_;  ///< idle timeout from here
  SourceInfo info_;
  DdsSourceCounters counters_;
  std::string skip_reason_;
  std::atomic<bool> interrupted_{false};
};

}  // namespace

std::unique_ptr<FrameSource> make_dds_source(const DdsSourceOptions& options) {
  return std::make_unique<DdsFrameSource>(options);
}

const DdsSourceCounters* dds_source_counters(const FrameSource& source) {
  const auto* s = dynamic_cast<const DdsFrameSource*>(&source);
  return s != nullptr ? &s->dds_counters() : nullptr;
}

std::optional<DdsSourcePublishers> dds_source_publishers(const FrameSource& source) {
  const auto* s = dynamic_cast<const DdsFrameSource*>(&source);
  if (s == nullptr) return std::nullopt;
  return s->publishers();
}

// ---------------------------------------------------------------------------------------------

class DdsFramePublisher::Impl {
 public:
  explicit Impl(DdsFramePublisherOptions o) : options_(std::move(o)), participant_(options_.dds) {
    Qos q;
    q.best_effort().volatile_durability().keep_last(2);
    const std::string ct = options_.colour_topic.empty() ? options_.dds.topic(dds_topics::kKeptColour)
                                                         : options_.colour_topic;
    const std::string dt = options_.depth_topic.empty() ? options_.dds.topic(dds_topics::kKeptDepth)
                                                        : options_.depth_topic;
    colour_topic_ = create_topic(participant_, &sensor_msgs_msg_dds__Image__desc, ct);
    depth_topic_ = create_topic(participant_, &sensor_msgs_msg_dds__Image__desc, dt);
    colour_writer_ = make_entity(dds_create_writer(participant_.get(), colour_topic_.get(), q.get(), nullptr),
                                 "dds_create_writer(" + ct + ")");
    depth_writer_ = make_entity(dds_create_writer(participant_.get(), depth_topic_.get(), q.get(), nullptr),
                                "dds_create_writer(" + dt + ")");
  }

  bool publish(const Frame& f) noexcept {
    const auto w = std::uint32_t(f.width()), h = std::uint32_t(f.height());
    ImageSample img{};
    seconds_stamp(f.t_s, img.header.stamp.sec, img.header.stamp.nanosec);
    img.header.frame_id = dds_str(options_.frame_id);
    img.width = w;
    img.height = h;
    img.is_bigendian = 0;
    const bool colour = !f.colour.empty();
    img.encoding = dds_str(colour ? "rgb8" : "mono8");
    img.step = colour ? 3 * w : w;
    // Rgb8 is three packed bytes, so the colour image already is rgb8 row-major.
    static_assert(sizeof(Rgb8) == 3);
    const void* pixels = colour ? static_cast<const void*>(f.colour.data())
                                : static_cast<const void*>(f.intensity.data());
    img.data._buffer = static_cast<std::uint8_t*>(const_cast<void*>(pixels));
    img.data._length = img.step * h;
    img.data._maximum = img.data._length;
    img.data._release = false;
    bool ok = dds_write(colour_writer_.get(), &img) >= 0;
    img.encoding = dds_str("32FC1");
    img.step = 4 * w;
    img.data._buffer = reinterpret_cast<std::uint8_t*>(const_cast<float*>(f.depth_m.data()));
    img.data._length = img.step * h;
    img.data._maximum = img.data._length;
    ok = dds_write(depth_writer_.get(), &img) >= 0 && ok;
    return ok;
  }

 private:
  DdsFramePublisherOptions options_;
  Participant participant_;
  Entity colour_topic_, depth_topic_, colour_writer_, depth_writer_;
};

DdsFramePublisher::DdsFramePublisher(DdsFramePublisherOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
DdsFramePublisher::~DdsFramePublisher() = default;
bool DdsFramePublisher::publish(const Frame& frame) noexcept { return impl_->publish(frame); }

}  // namespace slamadapt::runtime
