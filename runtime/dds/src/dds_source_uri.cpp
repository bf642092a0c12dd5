// The `dds:` source string (see dds_source.hpp for its keys): parsed into DdsSourceOptions, and
// registered as open_source's `dds:` scheme when this library is loaded.
#include <map>
#include <stdexcept>
#include <string>

#include "slamadapt/base/parse_number.hpp"
#include "slamadapt/runtime/dds/dds_source.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime {
namespace {

/// A key's value by the project's one number parser; a bad one is a SourceError naming the key.
double number(const std::string& uri, const std::string& key, const std::string& value,
              const NumberRule& rule = NumberRule::any()) {
  try {
    return parse_number(value, "key '" + key + "'", rule);
  } catch (const std::invalid_argument& e) {
    throw SourceError("source '" + uri + "': " + e.what());
  }
}

}  // namespace

// open_source learns the `dds:` scheme when this library is loaded (any program that links
// slamadapt::dds); register_dds_source_scheme() does the same explicitly.
void register_dds_source_scheme() { register_source_scheme("dds", &open_dds_source); }
namespace {
[[maybe_unused]] const bool dds_scheme_registered = (register_dds_source_scheme(), true);
}  // namespace

std::unique_ptr<FrameSource> open_dds_source(const std::string& uri, const std::string& target,
                                             std::map<std::string, std::string>& params) {
  DdsSourceOptions o;
  if (target.empty()) {
    throw SourceError("source '" + uri + "': give the DDS domain id explicitly, e.g. dds:0");
  }
  o.dds.domain_id = int(number(uri, "domain", target, NumberRule::integer_in(0, 232)));
  const auto take = [&](const char* key, auto&& apply) {
    if (const auto it = params.find(key); it != params.end()) {
      apply(it->second);
      params.erase(it);
    }
  };
  take("ns", [&](const std::string& v) { o.dds.ns = v; });
  take("config", [&](const std::string& v) { o.dds.config_file = v; });
  // colour_topic: through open_source, `colour=` is every scheme's load-colour flag (0/1).
  take("colour", [&](const std::string& v) { o.colour_topic = v; });
  take("colour_topic", [&](const std::string& v) { o.colour_topic = v; });
  take("color_topic", [&](const std::string& v) { o.colour_topic = v; });
  take("depth", [&](const std::string& v) { o.depth_topic = v; });
  take("camera_info", [&](const std::string& v) { o.camera_info_topic = v; });
  int given = 0;
  take("fx", [&](const std::string& v) { o.intrinsics.fx = number(uri, "fx", v); ++given; });
  take("fy", [&](const std::string& v) { o.intrinsics.fy = number(uri, "fy", v); ++given; });
  take("cx", [&](const std::string& v) { o.intrinsics.cx = number(uri, "cx", v); ++given; });
  take("cy", [&](const std::string& v) { o.intrinsics.cy = number(uri, "cy", v); ++given; });
  if (given != 0 && given != 4) {
    throw SourceError("source '" + uri + "': give all of fx, fy, cx, cy (or none: CameraInfo)");
  }
  o.use_camera_info = given == 0;
  take("max_difference", [&](const std::string& v) {
    o.max_difference_s = number(uri, "max_difference", v);
  });
  take("idle_timeout", [&](const std::string& v) {
    o.idle_timeout_s = number(uri, "idle_timeout", v);
  });
  take("start_timeout", [&](const std::string& v) {
    o.start_timeout_s = number(uri, "start_timeout", v);
  });
  if (!params.empty()) {
    throw SourceError("source '" + uri + "': unknown option '" + params.begin()->first +
                      "' for dds (known: ns, config, colour_topic, depth, camera_info, fx, fy, cx, cy, "
                      "max_difference, idle_timeout, start_timeout)");
  }
  try {
    o.validate();
    return make_dds_source(o);
  } catch (const std::invalid_argument& e) {
    throw SourceError("source '" + uri + "': " + e.what());
  } catch (const DdsError& e) {
    throw SourceError("source '" + uri + "': " + e.what());
  }
}

}  // namespace slamadapt::runtime
