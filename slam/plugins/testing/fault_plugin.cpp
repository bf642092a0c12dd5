// A test plugin that misbehaves on purpose, by parameter, so that the runtime's fault handling is
// tested through the real plugin path (dlopen, the C ABI, PluginPipeline) and a real process
// (`slamadapt run --pipeline plugin:libslamadapt_plugin_test_faults.so --set fault=throw`).
//
// Tracking is a stand-in: the pose moves 1 cm along x per frame from the start pose, status OK.
// On the frames whose stream index i satisfies i % fault_every == fault_every - 1 it does what
// `fault` says:
//   none   nothing (a well-behaved plugin);
//   throw  lets a C++ exception escape process() (what the ABI forbids and a buggy plugin does);
//   fail   returns non-zero with a note (the ABI's way of saying the instance is broken);
//   stall  sleeps stall_ms inside process(), then returns a good pose;
//   nan    returns a pose of NaNs with status OK.
// Never installed; built with the tests (slam/plugins/CMakeLists.txt).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

#include "slamadapt/slam/plugin_abi.h"

namespace {

const slamadapt_param_desc kParams[] = {
    {"fault", SLAMADAPT_PARAM_CHOICE, 0, 0, "none|throw|fail|stall|nan", "none", SLAMADAPT_APPLY_LIVE,
     "", "what process() does on a faulty frame"},
    {"fault_every", SLAMADAPT_PARAM_INT, 1, 1000000, nullptr, "10", SLAMADAPT_APPLY_LIVE, "frames",
     "frame i is faulty when i % fault_every == fault_every - 1"},
    {"stall_ms", SLAMADAPT_PARAM_REAL, 0.0, 600000.0, nullptr, "1000", SLAMADAPT_APPLY_LIVE, "ms",
     "how long a stall lasts"},
};
constexpr std::size_t kParamCount = sizeof(kParams) / sizeof(kParams[0]);

struct FaultPlugin {
  std::string fault = "none";
  long fault_every = 10;
  double stall_ms = 1000.0;
  double T0[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  long frames_since_start = 0;

  bool set(const char* name, const char* value, std::string& why) {
    const std::string n = name;
    if (n == "fault") {
      fault = value;
    } else if (n == "fault_every") {
      fault_every = std::strtol(value, nullptr, 10);
      if (fault_every < 1) fault_every = 1;
    } else if (n == "stall_ms") {
      stall_ms = std::strtod(value, nullptr);
    } else {
      why = "unknown parameter '" + n + "'";
      return false;
    }
    return true;
  }

  int set_all(const slamadapt_param* params, std::size_t count, std::string& why) {
    for (std::size_t i = 0; i < count; ++i) {
      if (!set(params[i].name, params[i].value, why)) return 1;
    }
    return 0;
  }

  void process(const slamadapt_frame& f, slamadapt_track_result& r) {
    const bool faulty = f.index >= 0 && f.index % fault_every == fault_every - 1;
    if (faulty && fault == "throw") {
      throw std::runtime_error("fault plugin: thrown at frame " + std::to_string(f.index));
    }
    if (faulty && fault == "stall") {
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(stall_ms));
    }
    std::memcpy(r.T_world_cam, T0, sizeof T0);
    r.T_world_cam[3] += 0.01 * double(frames_since_start++);
    if (faulty && fault == "nan") {
      for (double& v : r.T_world_cam) v = std::numeric_limits<double>::quiet_NaN();
    }
    r.status = SLAMADAPT_TRACKING_OK;
    r.integrated = 1;
    r.total_ms = 0.1;
  }
};

FaultPlugin* self(void* instance) { return static_cast<FaultPlugin*>(instance); }

void set_error(char* error, std::size_t size, const std::string& text) {
  if (error != nullptr && size > 0) std::snprintf(error, size, "%s", text.c_str());
}

void* plugin_create(char*, size_t) { return new FaultPlugin(); }
void plugin_destroy(void* instance) { delete self(instance); }
const slamadapt_param_desc* plugin_describe(void*, size_t* count) {
  *count = kParamCount;
  return kParams;
}

int plugin_start(void* instance, const slamadapt_param* params, size_t count, const double T0[16],
                 char* error, size_t error_size) {
  std::string why;
  if (self(instance)->set_all(params, count, why) != 0) {
    set_error(error, error_size, why);
    return 1;
  }
  std::memcpy(self(instance)->T0, T0, sizeof self(instance)->T0);
  self(instance)->frames_since_start = 0;
  return 0;
}

// Not wrapped in try/catch on purpose: fault=throw lets the exception out.
int plugin_process(void* instance, const slamadapt_frame* frame, slamadapt_track_result* result) {
  FaultPlugin& p = *self(instance);
  if (p.fault == "fail" && frame->index % p.fault_every == p.fault_every - 1) {
    std::snprintf(result->note, sizeof(result->note), "fault plugin: failed at frame %lld",
                  static_cast<long long>(frame->index));
    return 1;
  }
  p.process(*frame, *result);
  return 0;
}

int plugin_apply(void* instance, const slamadapt_param* params, size_t count, char* error,
                 size_t error_size) {
  std::string why;
  const int rc = self(instance)->set_all(params, count, why);
  if (rc != 0) set_error(error, error_size, why);
  return rc;
}

const slamadapt_plugin_api kApi = {
    SLAMADAPT_PLUGIN_ABI_VERSION,
    sizeof(slamadapt_plugin_api),
    "test-faults",
    "test plugin that throws, fails, stalls or returns NaN poses on every fault_every-th frame",
    plugin_create,
    plugin_destroy,
    plugin_describe,
    plugin_start,
    plugin_process,
    plugin_apply,
    nullptr,
    nullptr,
};

}  // namespace

extern "C" SLAMADAPT_PLUGIN_EXPORT const slamadapt_plugin_api* slamadapt_plugin_entry(
    uint32_t host_abi_version) {
  return host_abi_version == SLAMADAPT_PLUGIN_ABI_VERSION ? &kApi : nullptr;
}
