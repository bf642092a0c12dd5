// The demo that `slamadapt run` runs without --source (docs/runtime.md, "The default run"): a scene
// that alternates slow and fast motion, a small simulated battery that runs low within the 20 s,
// the budget gate on the coarse-alignment flow, and the switcher options the shipped
// kinfu-synthetic-alternating.yaml was validated with. Each applies only when its option is not
// given; the defaults for any other source stay those of RuntimeOptions and `--battery sim`.
#pragma once

#include <string>

#include "number_option.hpp"
#include "run_args.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::cli {

inline constexpr const char* kDemoBattery = "sim:capacity_j=120";
inline constexpr const char* kDemoGate = "budget:align";
inline constexpr runtime::Measure kDemoMeasure = runtime::Measure::kAlign;
inline constexpr double kDemoDownMargin = 0.8;
inline constexpr double kDemoDownDwellS = 2.0;

/// Sets the source to the demo's (runtime::kDefaultSourceUri) and each other option that is unset
/// to the demo's value; returns the equivalent command line.
inline std::string apply_demo_defaults(RunArgs& a) {
  runtime::RunRequest& r = a.request;
  a.source = std::string(runtime::kDefaultSourceUri);
  std::string said = "slamadapt run --source '" + a.source + "'";
  if (a.battery.empty()) {
    a.battery = kDemoBattery;
    said.append(" --battery ").append(a.battery);
  }
  if (!r.gate) {
    r.gate = kDemoGate;
    said.append(" --gate ").append(*r.gate);
  }
  if (!r.intensity_measure) {
    r.intensity_measure = kDemoMeasure;
    said.append(" --intensity-measure ").append(runtime::to_string(kDemoMeasure));
  }
  if (!r.down_margin) {
    r.down_margin = kDemoDownMargin;
    said.append(" --down-margin ").append(format_number(kDemoDownMargin));
  }
  if (!r.down_dwell_s) {
    r.down_dwell_s = kDemoDownDwellS;
    said.append(" --down-dwell ").append(format_number(kDemoDownDwellS));
  }
  return said;
}

}  // namespace slamadapt::cli
