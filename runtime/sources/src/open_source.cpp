// open_source: parses the source string and dispatches to the scheme's factory.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "slamadapt/base/input_file.hpp"
#include "slamadapt/base/parse_number.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "source_factories.hpp"

namespace slamadapt::runtime {
namespace {

struct SchemeRegistry {
  std::mutex mutex;
  std::map<std::string, SchemeOpener> openers;
};

SchemeRegistry& scheme_registry() {
  static SchemeRegistry registry;
  return registry;
}

SchemeOpener registered_opener(const std::string& scheme) {
  SchemeRegistry& r = scheme_registry();
  const std::lock_guard lock(r.mutex);
  const auto it = r.openers.find(scheme);
  return it == r.openers.end() ? nullptr : it->second;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool parse_bool(const std::string& value, bool& out) {
  const std::string v = lower(value);
  if (v == "1" || v == "true" || v == "on" || v == "yes") return out = true, true;
  if (v == "0" || v == "false" || v == "off" || v == "no") return out = false, true;
  return false;
}

[[noreturn]] void bad_value(const std::string& uri, const std::string& key, const std::string& value,
                            const std::string& expected) {
  throw SourceError(uri + ": bad value '" + value + "' for '" + key + "' (expected " + expected + ")");
}

double number(const std::string& uri, const std::string& key, const std::string& value,
              const NumberRule& rule) {
  try {
    return parse_number(value, "key '" + key + "'", rule);
  } catch (const std::invalid_argument& e) {
    throw SourceError("source '" + uri + "': " + e.what());
  }
}

std::int64_t integer(const std::string& uri, const std::string& key, const std::string& value,
                     const NumberRule& rule) {
  try {
    return parse_integer(value, "key '" + key + "'", rule);
  } catch (const std::invalid_argument& e) {
    throw SourceError("source '" + uri + "': " + e.what());
  }
}

// Applies the keys every scheme understands to `options`; leaves the others in `params`.
// Returns true when a calibration key (fx, fy, cx, cy, depth_scale, calibration) was given.
bool apply_common(const std::string& uri, detail::QueryParams& params, SourceOptions& options) {
  std::map<std::string, double> pinhole_keys;
  std::string calibration_file;
  bool depth_scale_given = false;
  for (auto it = params.begin(); it != params.end();) {
    const std::string& key = it->first;
    const std::string& value = it->second;
    bool known = true;
    if (key == "playback") {
      const std::string v = lower(value);
      if (v == "fast") options.playback = PlaybackMode::kAsFastAsConsumed;
      else if (v == "realtime" || v == "real-time") options.playback = PlaybackMode::kRealTime;
      else bad_value(uri, key, value, "fast or realtime");
    } else if (key == "speed") {
      options.speed = number(uri, key, value, NumberRule::positive());
    } else if (key == "intrinsics") {
      const auto preset = parse_intrinsics_preset(value);
      if (!preset) bad_value(uri, key, value, "auto, tum, freiburg1, freiburg2, freiburg3 or icl");
      options.intrinsics = *preset;
    } else if (key == "undistort") {
      if (!parse_bool(value, options.undistort)) bad_value(uri, key, value, "0 or 1");
    } else if (key == "undistort_depth") {
      if (!parse_bool(value, options.undistort_depth)) bad_value(uri, key, value, "0 or 1");
    } else if (key == "colour" || key == "color") {
      if (!parse_bool(value, options.load_colour)) bad_value(uri, key, value, "0 or 1");
    } else if (key == "max_frames") {
      options.max_frames = integer(uri, key, value, NumberRule::integer_from(0));
    } else if (key == "depth_scale") {
      options.depth_scale = number(uri, key, value, NumberRule::positive());
      depth_scale_given = true;
    } else if (key == "calibration") {
      calibration_file = value;
    } else if (key == "fx" || key == "fy") {
      pinhole_keys[key] = number(uri, key, value, NumberRule::positive());
    } else if (key == "cx" || key == "cy") {
      pinhole_keys[key] = number(uri, key, value, NumberRule::any());
    } else {
      known = false;
    }
    it = known ? params.erase(it) : std::next(it);
  }
  if (!calibration_file.empty()) {
    if (!pinhole_keys.empty()) {
      throw SourceError("source '" + uri + "': give calibration=FILE or fx, fy, cx, cy, not both");
    }
    const CalibrationFile file = read_calibration_file(calibration_file);
    options.calibration_file = calibration_file;
    options.pinhole = file.pinhole;
    if (file.depth_scale && !depth_scale_given) options.depth_scale = *file.depth_scale;
  } else if (!pinhole_keys.empty()) {
    for (const char* key : {"fx", "fy", "cx", "cy"}) {
      if (!pinhole_keys.count(key)) {
        throw SourceError("source '" + uri + "': key '" + key +
                          "' missing: fx, fy, cx and cy are given together (pixels)");
      }
    }
    options.pinhole = Intrinsics{pinhole_keys["fx"], pinhole_keys["fy"], pinhole_keys["cx"],
                                 pinhole_keys["cy"]};
  }
  return !calibration_file.empty() || !pinhole_keys.empty() || depth_scale_given;
}

/// SourceOptions::validate, its std::invalid_argument as a SourceError naming the source.
void validate_for(const std::string& uri, const SourceOptions& options) {
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw SourceError("source '" + uri + "': " + e.what());
  }
}

/// Cuts the query ("?key=value&key=value") off `target` and returns its keys; empty items are
/// skipped, a key given twice is refused (neither silently wins).
detail::QueryParams split_query(const std::string& uri, std::string& target) {
  detail::QueryParams params;
  if (const auto q = target.find('?'); q != std::string::npos) {
    const std::string query = target.substr(q + 1);
    target.resize(q);
    std::size_t start = 0;
    while (start <= query.size()) {
      const auto amp = std::min(query.find('&', start), query.size());
      const std::string item = query.substr(start, amp - start);
      start = amp + 1;
      if (item.empty()) continue;
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw SourceError("source '" + uri + "': malformed option '" + item + "' (expected key=value)");
      }
      const std::string key = item.substr(0, eq);
      if (const auto it = params.find(key); it != params.end()) {
        throw SourceError("source '" + uri + "': key '" + key + "' given twice ('" + it->second +
                          "' and '" + item.substr(eq + 1) + "')");
      }
      params.emplace(key, item.substr(eq + 1));
    }
  }
  return params;
}

}  // namespace

void register_source_scheme(std::string scheme, SchemeOpener opener) {
  SchemeRegistry& r = scheme_registry();
  const std::lock_guard lock(r.mutex);
  r.openers[lower(scheme)] = opener;
}

Calibration calibration_of(IntrinsicsPreset preset) {
  switch (preset) {
    case IntrinsicsPreset::kTumRecommended:
      return {{525.0, 525.0, 319.5, 239.5}};
    case IntrinsicsPreset::kFreiburg1:
      return {{517.3, 516.5, 318.6, 255.3}, 0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
    case IntrinsicsPreset::kFreiburg2:
      return {{520.9, 521.0, 325.1, 249.7}, 0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
    case IntrinsicsPreset::kFreiburg3:
      return {{535.4, 539.2, 320.1, 247.6}};
    case IntrinsicsPreset::kIclNuim:
      // ICL-NUIM publishes fy = -480.0 (POV-Ray's y-up camera); its TUM-layout PNGs are stored
      // top row first and its TUM-layout poses use the y-down camera, so the pinhole model with
      // the usual axes has fy = +480.0. See docs/sources.md.
      return {{481.20, 480.00, 319.50, 239.50}};
    case IntrinsicsPreset::kAuto:
      break;
  }
  throw std::invalid_argument("calibration_of: kAuto is resolved per scheme and has no calibration");
}

CalibrationFile read_calibration_file(const std::string& path) {
  std::string text;
  if (const std::string why = read_input_file(path, kMaxTextFileBytes, text); !why.empty()) {
    throw SourceError("calibration file " + path + ": cannot open it: it " + why);
  }
  std::istringstream in(std::move(text));
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string field; fields >> field;) f.push_back(field);
    if (f.empty() || f.front().front() == '#') continue;
    const std::string where = path + ":" + std::to_string(line_no) + ":";
    if (f.size() != 4 && f.size() != 5) {
      throw SourceError(where + " expected 'fx fy cx cy [depth_scale]', got " +
                        std::to_string(f.size()) + " fields");
    }
    CalibrationFile c;
    try {
      c.pinhole.fx = parse_number(f[0], where + " fx", NumberRule::positive());
      c.pinhole.fy = parse_number(f[1], where + " fy", NumberRule::positive());
      c.pinhole.cx = parse_number(f[2], where + " cx", NumberRule::any());
      c.pinhole.cy = parse_number(f[3], where + " cy", NumberRule::any());
      if (f.size() == 5) {
        c.depth_scale = parse_number(f[4], where + " depth_scale", NumberRule::positive());
      }
    } catch (const std::invalid_argument& e) {
      throw SourceError(std::string("calibration file ") + e.what());
    }
    return c;
  }
  throw SourceError("calibration file " + path + ": no 'fx fy cx cy' line");
}

std::optional<IntrinsicsPreset> parse_intrinsics_preset(std::string_view name) {
  const std::string n = lower(name);
  if (n == "auto") return IntrinsicsPreset::kAuto;
  if (n == "tum" || n == "recommended") return IntrinsicsPreset::kTumRecommended;
  if (n == "freiburg1" || n == "fr1") return IntrinsicsPreset::kFreiburg1;
  if (n == "freiburg2" || n == "fr2") return IntrinsicsPreset::kFreiburg2;
  if (n == "freiburg3" || n == "fr3") return IntrinsicsPreset::kFreiburg3;
  if (n == "icl" || n == "icl-nuim" || n == "iclnuim") return IntrinsicsPreset::kIclNuim;
  return std::nullopt;
}

void SourceOptions::validate() const {
  if (!(speed > 0.0) || !std::isfinite(speed))
    throw std::invalid_argument("SourceOptions::speed must be a finite number > 0, got " + std::to_string(speed));
  if (queue_capacity < 1) throw std::invalid_argument("SourceOptions::queue_capacity must be >= 1");
  if (!(max_difference_s > 0.0) || !std::isfinite(max_difference_s))
    throw std::invalid_argument("SourceOptions::max_difference_s must be > 0, got " +
                                std::to_string(max_difference_s));
  if (!(depth_scale > 0.0) || !std::isfinite(depth_scale))
    throw std::invalid_argument("SourceOptions::depth_scale must be a finite number > 0 (units per "
                                "metre), got " + std::to_string(depth_scale));
  if (pinhole && !(pinhole->fx > 0.0 && pinhole->fy > 0.0 && std::isfinite(pinhole->cx) &&
                   std::isfinite(pinhole->cy)))
    throw std::invalid_argument("SourceOptions::pinhole needs fx, fy > 0 and finite cx, cy");
  if (max_frames && *max_frames < 0)
    throw std::invalid_argument("SourceOptions::max_frames must be >= 0");
}

std::unique_ptr<FrameSource> open_source(std::string_view uri_view, const SourceOptions& options_in) {
  // A plain folder (keys may follow after '?') is a TUM folder, as `divergence` has always read it.
  const std::string given(uri_view);
  std::error_code ec;
  const bool plain_folder = std::filesystem::is_directory(given.substr(0, given.find('?')), ec);
  const std::string uri = plain_folder ? "tum:" + given : given;
  const auto colon = uri.find(':');
  if (colon == std::string::npos) {
    throw SourceError("source '" + uri +
                      "': no such folder; expected a folder or SCHEME:TARGET, e.g. tum:PATH, icl:PATH, "
                      "synthetic:handheld, openni2:DEVICE_OR_ONI_FILE, dds:DOMAIN_ID, concat:SRC1,SRC2, loop:SRC");
  }
  const std::string scheme = lower(uri.substr(0, colon));
  std::string target = uri.substr(colon + 1);
  if (scheme == "concat") {  // its parts carry their own keys: no query of its own
    validate_for(uri, options_in);
    auto source = detail::open_concat(uri, target, options_in);
    if (options_in.playback == PlaybackMode::kRealTime) source = make_realtime(std::move(source), options_in);
    return source;
  }
  if (scheme == "loop") {  // its part carries its own keys: no query of its own
    validate_for(uri, options_in);
    auto source = detail::open_loop(uri, target, options_in);
    if (options_in.playback == PlaybackMode::kRealTime) source = make_realtime(std::move(source), options_in);
    return source;
  }
  detail::QueryParams params = split_query(uri, target);
  SourceOptions options = options_in;
  const bool calibration_given = apply_common(uri, params, options);
  if (calibration_given && scheme != "tum" && scheme != "icl") {
    throw SourceError("source '" + uri + "': the calibration keys (fx, fy, cx, cy, depth_scale, "
                      "calibration) are for dataset folders (tum:, icl:); " + scheme +
                      ": sources bring their own intrinsics and depth units");
  }
  validate_for(uri, options);

  std::unique_ptr<FrameSource> source;
  if (scheme == "tum" || scheme == "icl") {
    // groundtruth=FILE: another trajectory (TUM format) as the folder's ground truth, e.g. a
    // reference run's trajectory where there is no motion capture (docs/dse.md, "References").
    if (const auto gt = params.find("groundtruth"); gt != params.end()) {
      if (gt->second.empty()) bad_value(uri, "groundtruth", "", "a TUM trajectory file");
      options.groundtruth_file = gt->second;
      params.erase(gt);
    }
    if (!params.empty()) {
      throw SourceError("source '" + uri + "': unknown option '" + params.begin()->first + "' for " + scheme);
    }
    source = detail::open_tum_folder(uri, target, scheme == "icl" ? detail::DatasetKind::kIclNuim : detail::DatasetKind::kTum, options);
  } else if (scheme == "synthetic") {
    source = detail::open_synthetic(uri, target, params, options);
    if (!params.empty()) {
      throw SourceError("source '" + uri + "': unknown option '" + params.begin()->first +
                        "' for synthetic (known: seed, width, height, frames, noise, rate)");
    }
  } else if (scheme == "openni2") {
    if (!params.empty()) {
      throw SourceError("source '" + uri + "': unknown option '" + params.begin()->first + "' for openni2");
    }
    source = detail::open_openni2(uri, target, options);
  } else if (const SchemeOpener opener = registered_opener(scheme)) {
    source = opener(uri, target, params);
  } else {
    throw SourceError("source '" + uri + "': unknown scheme '" + scheme +
                      "' (known: tum, icl, synthetic, openni2, concat, loop, and dds when the program links "
                      "slamadapt::dds)");
  }
  if (options.playback == PlaybackMode::kRealTime) source = make_realtime(std::move(source), options);
  return source;
}

}  // namespace slamadapt::runtime
