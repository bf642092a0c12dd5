// PluginPipeline: a Pipeline backed by a shared library speaking plugin_abi.h.
#include "slamadapt/slam/plugin.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/params.hpp"
#include "slamadapt/slam/plugin_abi.h"

namespace slamadapt::slam {
namespace {

static_assert(sizeof(slamadapt::Rgb8) == 3, "colour pixels must be packed R G B for the ABI");

constexpr std::size_t kErrorSize = 512;

/// Text form of a value for the ABI: exact for reals (17 significant digits).
std::string value_text(const ParamValue& value) {
  if (const auto* real = std::get_if<double>(&value)) {
    std::array<char, 64> buffer{};
    std::snprintf(buffer.data(), buffer.size(), "%.17g", *real);
    return buffer.data();
  }
  return to_string(value);
}

std::vector<std::string> split_choices(const char* text) {
  std::vector<std::string> out;
  if (text == nullptr) return out;
  std::string current;
  for (const char* p = text; *p != '\0'; ++p) {
    if (*p == '|') {
      out.push_back(current);
      current.clear();
    } else {
      current += *p;
    }
  }
  out.push_back(current);
  return out;
}

void to_row_major(const Eigen::Isometry3d& T, double out[16]) {
  const Eigen::Matrix4d& m = T.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out[r * 4 + c] = m(r, c);
  }
}

/// Keeps the library loaded while any instance made from it is alive.
using LibraryHandle = std::shared_ptr<void>;

}  // namespace

struct PluginPipeline::Impl {
  LibraryHandle library;  // declared first: released last
  std::string path;
  const slamadapt_plugin_api* api = nullptr;
  void* instance = nullptr;
  std::vector<ParamDescription> descriptions;
  ParamSet current;
  bool started = false;
  bool broken = false;

  ~Impl() {
    if (instance != nullptr) api->destroy(instance);
  }

  [[noreturn]] void fail(const std::string& what, const char* error) const {
    throw PluginError("plugin '" + path + "': " + what +
                      (error != nullptr && *error != '\0' ? ": " + std::string(error) : ""));
  }

  /// Text pairs for the plugin; the strings live in `storage`.
  static std::vector<slamadapt_param> to_abi(const ParamSet& params,
                                             std::vector<std::string>& storage) {
    storage.clear();
    storage.reserve(params.size() * 2);
    for (const auto& [name, value] : params) {
      storage.push_back(name);
      storage.push_back(value_text(value));
    }
    std::vector<slamadapt_param> out;
    for (std::size_t k = 0; k < storage.size(); k += 2) {
      out.push_back({storage[k].c_str(), storage[k + 1].c_str()});
    }
    return out;
  }

  void read_descriptions() {
    std::size_t count = 0;
    const slamadapt_param_desc* table = api->describe_params(instance, &count);
    if (count > 0 && table == nullptr) fail("describe_params returned NULL for " +
                                            std::to_string(count) + " parameters", nullptr);
    std::set<std::string> seen;
    for (std::size_t k = 0; k < count; ++k) {
      const slamadapt_param_desc& d = table[k];
      const std::string where = "parameter " + std::to_string(k);
      if (d.name == nullptr || *d.name == '\0') fail(where + " has no name", nullptr);
      const std::string label = "parameter '" + std::string(d.name) + "'";
      if (!seen.insert(d.name).second) fail(label + " is described twice", nullptr);
      ParamDescription out;
      out.name = d.name;
      switch (d.type) {
        case SLAMADAPT_PARAM_BOOL: out.type = ParamType::kBool; break;
        case SLAMADAPT_PARAM_INT: out.type = ParamType::kInt; break;
        case SLAMADAPT_PARAM_REAL: out.type = ParamType::kReal; break;
        case SLAMADAPT_PARAM_CHOICE: out.type = ParamType::kChoice; break;
        default: fail(label + " has unknown type " + std::to_string(d.type), nullptr);
      }
      switch (d.apply) {
        case SLAMADAPT_APPLY_LIVE: out.apply = ApplyMode::kLive; break;
        case SLAMADAPT_APPLY_RESAMPLE: out.apply = ApplyMode::kResample; break;
        case SLAMADAPT_APPLY_REINIT: out.apply = ApplyMode::kReinit; break;
        default: fail(label + " has unknown apply mode " + std::to_string(d.apply), nullptr);
      }
      out.min = d.min;
      out.max = d.max;
      if ((out.type == ParamType::kInt || out.type == ParamType::kReal) &&
          !(std::isfinite(d.min) && std::isfinite(d.max) && d.min <= d.max)) {
        fail(label + " has an invalid range", nullptr);
      }
      out.choices = split_choices(d.choices);
      if (out.type == ParamType::kChoice && out.choices.empty()) {
        fail(label + " is a choice without choices", nullptr);
      }
      out.unit = d.unit != nullptr ? d.unit : "";
      out.doc = d.doc != nullptr ? d.doc : "";
      if (d.default_value == nullptr) fail(label + " has no default value", nullptr);
      try {
        out.default_value = parse_param_value(out, d.default_value);
      } catch (const ParamError& e) {
        fail(label + " has an invalid default value", e.what());
      }
      descriptions.push_back(std::move(out));
    }
  }
};

std::unique_ptr<PluginPipeline> PluginPipeline::load(const std::string& library_path) {
  auto impl = std::make_unique<Impl>();
  impl->path = library_path;
  std::error_code ec;
  if (!std::filesystem::exists(library_path, ec)) {
    throw PluginError("plugin '" + library_path + "': file not found");
  }
  // RTLD_LOCAL: two plugins may bring different versions of the same library.
  void* handle = dlopen(library_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* reason = dlerror();
    impl->fail("cannot load shared library", reason);
  }
  impl->library = LibraryHandle(handle, [](void* h) { dlclose(h); });
  dlerror();
  void* symbol = dlsym(handle, SLAMADAPT_PLUGIN_ENTRY_SYMBOL);
  if (symbol == nullptr) {
    impl->fail(std::string("not a slamadapt plugin: symbol '") + SLAMADAPT_PLUGIN_ENTRY_SYMBOL +
                   "' not found",
               nullptr);
  }
  auto entry = reinterpret_cast<slamadapt_plugin_entry_fn>(symbol);
  const slamadapt_plugin_api* api = entry(SLAMADAPT_PLUGIN_ABI_VERSION);
  if (api == nullptr) {
    impl->fail("the plugin refuses host ABI version " + std::to_string(SLAMADAPT_PLUGIN_ABI_VERSION),
               nullptr);
  }
  if (api->abi_version != SLAMADAPT_PLUGIN_ABI_VERSION) {
    impl->fail("ABI version mismatch: the plugin was built for ABI version " +
                   std::to_string(api->abi_version) + ", this slamadapt speaks version " +
                   std::to_string(SLAMADAPT_PLUGIN_ABI_VERSION) + " (rebuild the plugin)",
               nullptr);
  }
  if (api->struct_size < sizeof(slamadapt_plugin_api)) {
    impl->fail("function table too small (" + std::to_string(api->struct_size) + " bytes, need " +
                   std::to_string(sizeof(slamadapt_plugin_api)) + ")",
               nullptr);
  }
  const std::pair<const char*, bool> required[] = {
      {"create", api->create != nullptr},
      {"destroy", api->destroy != nullptr},
      {"describe_params", api->describe_params != nullptr},
      {"start", api->start != nullptr},
      {"process", api->process != nullptr},
      {"apply_params", api->apply_params != nullptr},
  };
  for (const auto& [fn, present] : required) {
    if (!present) impl->fail(std::string("mandatory function '") + fn + "' is NULL", nullptr);
  }
  impl->api = api;
  std::array<char, kErrorSize> error{};
  impl->instance = api->create(error.data(), error.size());
  if (impl->instance == nullptr) impl->fail("create failed", error.data());
  impl->read_descriptions();
  impl->current = default_params(impl->descriptions);
  return std::unique_ptr<PluginPipeline>(new PluginPipeline(std::move(impl)));
}

PluginPipeline::PluginPipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PluginPipeline::~PluginPipeline() = default;

std::string PluginPipeline::name() const {
  return impl_->api->name != nullptr ? impl_->api->name : "plugin";
}

std::string PluginPipeline::description() const {
  return impl_->api->description != nullptr ? impl_->api->description : "";
}

const std::string& PluginPipeline::library_path() const { return impl_->path; }

std::vector<ParamDescription> PluginPipeline::describe_params() const {
  return impl_->descriptions;
}

void PluginPipeline::start(const ParamSet& params, const Eigen::Isometry3d& T_world_cam0) {
  const ParamSet full =
      merge_params(impl_->descriptions, default_params(impl_->descriptions), params, name());
  std::vector<std::string> storage;
  const std::vector<slamadapt_param> abi = Impl::to_abi(full, storage);
  double T0[16];
  to_row_major(T_world_cam0, T0);
  std::array<char, kErrorSize> error{};
  if (impl_->api->start(impl_->instance, abi.data(), abi.size(), T0, error.data(), error.size()) !=
      0) {
    impl_->started = false;
    impl_->fail("start failed", error.data());
  }
  impl_->current = full;
  impl_->started = true;
  impl_->broken = false;
}

TrackResult PluginPipeline::process(const Frame& frame) {
  TrackResult result;
  result.status = TrackingStatus::kLost;
  if (!impl_->started || impl_->broken) {
    result.note = impl_->broken ? "plugin instance failed earlier; call start() again"
                                : "pipeline not started";
    return result;
  }
  if (frame.intensity.empty() || frame.depth_m.width != frame.intensity.width ||
      frame.depth_m.height != frame.intensity.height) {
    result.note = "frame rejected: depth and intensity sizes differ or the frame is empty";
    return result;
  }
  slamadapt_frame in{};
  in.t_s = frame.t_s;
  in.index = frame.index;
  in.width = frame.intensity.width;
  in.height = frame.intensity.height;
  in.intensity = frame.intensity.data();
  in.depth_m = frame.depth_m.data();
  const bool has_rgb =
      frame.colour.width == frame.intensity.width && frame.colour.height == frame.intensity.height;
  in.rgb = has_rgb ? reinterpret_cast<const std::uint8_t*>(frame.colour.data()) : nullptr;
  in.fx = frame.intrinsics.fx;
  in.fy = frame.intrinsics.fy;
  in.cx = frame.intrinsics.cx;
  in.cy = frame.intrinsics.cy;

  slamadapt_track_result out{};
  const int rc = impl_->api->process(impl_->instance, &in, &out);
  out.note[SLAMADAPT_NOTE_SIZE - 1] = '\0';
  if (rc != 0) {
    // A broken instance is a fault, not a lost frame: the caller (the runtime) restarts the
    // pipeline, whose start() makes the instance usable again.
    impl_->broken = true;
    impl_->fail("process failed at frame " + std::to_string(frame.index), out.note);
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = out.T_world_cam[r * 4 + c];
  }
  if (!m.allFinite()) {
    // Passed on as it is, marked lost: a non-finite pose is the caller's to treat as a fault (the
    // runtime discards it and restarts at the last good pose); it is never made a good one here.
    result.T_world_cam.matrix() = m;
    result.note = "plugin returned a non-finite pose";
    return result;
  }
  result.T_world_cam.matrix() = m;
  switch (out.status) {
    case SLAMADAPT_TRACKING_OK: result.status = TrackingStatus::kOk; break;
    case SLAMADAPT_TRACKING_DEGRADED: result.status = TrackingStatus::kDegraded; break;
    default: result.status = TrackingStatus::kLost; break;
  }
  result.integrated = out.integrated != 0;
  result.map_restarted = out.map_restarted != 0;
  result.timings.preprocess_ms = out.preprocess_ms;
  result.timings.track_ms = out.track_ms;
  result.timings.integrate_ms = out.integrate_ms;
  result.timings.raycast_ms = out.raycast_ms;
  result.timings.total_ms = out.total_ms;
  // slamadapt_track_result carries no tracking measurements: result.quality stays NaN (unknown).
  if (out.note[0] != '\0') result.note = out.note;
  return result;
}

ApplyResult PluginPipeline::apply_params(const ParamSet& params) {
  const ParamSet merged = merge_params(impl_->descriptions, impl_->current, params, name());
  ApplyResult result;
  ParamSet changed;
  for (const auto& [param_name, value] : merged) {
    const auto it = impl_->current.find(param_name);
    if (it != impl_->current.end() && it->second == value) continue;
    changed[param_name] = value;
    result.changed.push_back(param_name);
    const ParamDescription* d = find_param(impl_->descriptions, param_name);
    if (d != nullptr && int(d->apply) > int(result.cost)) result.cost = d->apply;
  }
  if (changed.empty()) return result;
  if (impl_->started) {
    std::vector<std::string> storage;
    const std::vector<slamadapt_param> abi = Impl::to_abi(changed, storage);
    std::array<char, kErrorSize> error{};
    if (impl_->api->apply_params(impl_->instance, abi.data(), abi.size(), error.data(),
                                 error.size()) != 0) {
      impl_->fail("apply_params failed (parameters unchanged)", error.data());
    }
  }
  impl_->current = merged;
  return result;
}

ParamSet PluginPipeline::params() const { return impl_->current; }

double PluginPipeline::render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics,
                              IntensityImage& intensity, DepthImage& depth_m) const {
  if (impl_->api->render == nullptr || !impl_->started || intensity.empty() ||
      depth_m.width != intensity.width || depth_m.height != intensity.height) {
    return 0.0;
  }
  double T[16];
  to_row_major(T_world_cam, T);
  return impl_->api->render(impl_->instance, T, intrinsics.fx, intrinsics.fy, intrinsics.cx,
                            intrinsics.cy, intensity.width, intensity.height, intensity.data(),
                            depth_m.data());
}

void PluginPipeline::export_map(const std::string& ply_path) const {
  if (impl_->api->export_map == nullptr) {
    throw std::runtime_error("plugin '" + impl_->path + "' (" + name() +
                             ") cannot export a map (export_map is NULL)");
  }
  std::array<char, kErrorSize> error{};
  if (impl_->api->export_map(impl_->instance, ply_path.c_str(), error.data(), error.size()) != 0) {
    impl_->fail("export_map to '" + ply_path + "' failed", error.data());
  }
}

std::unique_ptr<Pipeline> load_plugin_pipeline(const std::string& library_path) {
  return PluginPipeline::load(library_path);
}

namespace {
// make_pipeline("plugin:/path/libfoo.so") loads a plugin. The registry is a function-local static,
// so registering from a static initialiser is safe.
[[maybe_unused]] const bool kPluginFactoryRegistered = [] {
  register_pipeline(
      "plugin:",
      [](std::string_view path) { return load_plugin_pipeline(std::string(path)); },
      "external SLAM system from a shared library (plugin_abi.h): plugin:/path/to/lib.so");
  return true;
}();
}  // namespace

}  // namespace slamadapt::slam
