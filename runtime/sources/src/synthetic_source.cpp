// Synthetic scene source: the preset's scene along the preset's trajectory, one frame per 1/rate s.
#include <cstdint>
#include <limits>
#include <type_traits>
#include <sstream>
#include <stdexcept>

#include "slamadapt/base/parse_number.hpp"
#include "source_factories.hpp"
#include "synthetic_detail.hpp"

namespace slamadapt::runtime {
namespace {

class SyntheticSource final : public FrameSource {
 public:
  explicit SyntheticSource(const SyntheticOptions& options, std::string uri)
      : options_(options),
        scene_(SyntheticScene::generate(options.preset, options.seed)),
        trajectory_(options.preset, options.seed) {
    render_.width = options.width;
    render_.height = options.height;
    render_.colour = options.colour;
    render_.noise = options.noise;
    render_.noise_model = options.noise_model;
    info_.uri = std::move(uri);
    info_.width = options.width;
    info_.height = options.height;
    info_.intrinsics = Intrinsics{}.scaled(options.width / 640.0);
    info_.intrinsics.cy = (options.height - 1) / 2.0;  // any aspect ratio: centred
    info_.nominal_rate_hz = options.rate_hz;
    info_.frame_count = options.frames;
    info_.has_ground_truth = true;
    std::ostringstream d;
    d << "synthetic scene '" << to_string(options.preset) << "' seed " << options.seed << ", "
      << options.frames << " frames " << options.width << "x" << options.height << " at "
      << options.rate_hz << " Hz, noise " << (options.noise ? "on" : "off") << ", "
      << scene_.object_count() << " objects";
    info_.description = d.str();
  }

  const SourceInfo& info() const override { return info_; }
  SourceCounters counters() const override { return counters_; }

  PullResult next(Frame& frame) override {
    if (next_ >= options_.frames) return {PullStatus::kEnd, {}};
    const std::int64_t k = next_++;
    const double t = double(k) / options_.rate_hz;
    render_.noise_seed = detail::mix64(options_.seed * 0x9E3779B97F4A7C15ull ^ std::uint64_t(k));
    scene_.render(trajectory_.T_world_cam(t), info_.intrinsics, frame, render_);
    frame.t_s = t;
    frame.index = k;
    ++counters_.delivered;
    return {PullStatus::kFrame, {}};
  }

 private:
  SyntheticOptions options_;
  SyntheticScene scene_;
  SyntheticTrajectory trajectory_;
  RenderOptions render_;
  SourceInfo info_;
  SourceCounters counters_;
  std::int64_t next_ = 0;
};

}  // namespace

void SyntheticOptions::validate() const {
  if (width < 8 || height < 8 || width > 4096 || height > 4096) {
    throw std::invalid_argument("SyntheticOptions: width and height must be in [8, 4096], got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  if (frames < 0) throw std::invalid_argument("SyntheticOptions::frames must be >= 0");
  if (!(rate_hz > 0.0) || rate_hz > 10000.0) {
    throw std::invalid_argument("SyntheticOptions::rate_hz must be in (0, 10000]");
  }
  noise_model.validate();
}

std::unique_ptr<FrameSource> make_synthetic_source(const SyntheticOptions& options) {
  options.validate();
  return std::make_unique<SyntheticSource>(options, "synthetic:" + std::string(to_string(options.preset)));
}

namespace detail {

std::unique_ptr<FrameSource> open_synthetic(const std::string& uri, const std::string& preset_name,
                                            QueryParams& params, const SourceOptions& source_options) {
  SyntheticOptions options;
  const std::string name = preset_name.empty() ? "handheld" : preset_name;
  const auto preset = parse_synthetic_preset(name);
  if (!preset) {
    throw SourceError(uri + ": unknown synthetic preset '" + name +
                      "' (known: handheld, drone, vacuum, alternating)");
  }
  options.preset = *preset;
  const auto take_int = [&](const char* key, auto& field, double lo, double hi) {
    const auto it = params.find(key);
    if (it == params.end()) return;
    try {
      const std::int64_t v = parse_integer(it->second, std::string("key '") + key + "'",
                                           NumberRule::integer_in(lo, hi));
      field = static_cast<std::remove_reference_t<decltype(field)>>(v);
    } catch (const std::invalid_argument& e) {
      throw SourceError(uri + ": " + e.what());
    }
    params.erase(it);
  };
  const bool width_given = params.count("width") > 0;
  const bool height_given = params.count("height") > 0;
  take_int("seed", options.seed, 0, double(std::numeric_limits<std::int64_t>::max()));
  take_int("width", options.width, 8, 4096);
  take_int("height", options.height, 8, 4096);
  take_int("frames", options.frames, 0, double(std::numeric_limits<std::int64_t>::max()));
  if (width_given && !height_given) options.height = options.width * 3 / 4;  // 4:3 like the Kinect
  if (const auto it = params.find("noise"); it != params.end()) {
    if (it->second == "1" || it->second == "true" || it->second == "on") options.noise = true;
    else if (it->second == "0" || it->second == "false" || it->second == "off") options.noise = false;
    else throw SourceError(uri + ": bad value '" + it->second + "' for 'noise' (expected 0 or 1)");
    params.erase(it);
  }
  if (const auto it = params.find("rate"); it != params.end()) {
    try {
      options.rate_hz = parse_number(it->second, "key 'rate' (Hz)", NumberRule{0.0, 10000.0, true});
    } catch (const std::invalid_argument& e) {
      throw SourceError(uri + ": " + e.what());
    }
    params.erase(it);
  }
  if (source_options.max_frames) options.frames = std::min(options.frames, *source_options.max_frames);
  options.colour = source_options.load_colour;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw SourceError(uri + ": " + e.what());
  }
  auto source = std::make_unique<SyntheticSource>(options, uri);
  return source;
}

}  // namespace detail
}  // namespace slamadapt::runtime
