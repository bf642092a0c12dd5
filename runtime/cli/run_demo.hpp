// The demo that `slamadapt run` runs without --source (docs/runtime.md, "The default run"): a scene
// that alternates slow and fast motion, a small simulated battery that runs low within the 20 s,
// the budget gate on the coarse-alignment flow, and the switcher options the shipped
// kinfu-synthetic-alternating.yaml was validated with. Each applies only when its option is not
// given; the defaults for any other source stay those of RuntimeOptions and `--battery sim`.
#pragma once

#include <optional>
#include <string>

#include "number_option.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::cli {

inline constexpr const char* kDemoBattery = "sim:capacity_j=120";
inline constexpr const char* kDemoGate = "budget:align";
inline constexpr const char* kDemoMeasure = "align";
inline constexpr double kDemoDownMargin = 0.8;
inline constexpr double kDemoDownDwellS = 2.0;

/// Sets `source` to the demo's (runtime::kDefaultSourceUri) and each other option that is empty to
/// the demo's value; returns the equivalent command line.
inline std::string apply_demo_defaults(std::string& source, std::string& battery, std::string& gate,
                                       std::string& intensity_measure,
                                       std::optional<double>& down_margin,
                                       std::optional<double>& down_dwell_s) {
  source = std::string(runtime::kDefaultSourceUri);
  std::string said = "slamadapt run --source '" + source + "'";
  if (battery.empty()) {
    battery = kDemoBattery;
    said.append(" --battery ").append(battery);
  }
  if (gate.empty()) {
    gate = kDemoGate;
    said.append(" --gate ").append(gate);
  }
  if (intensity_measure.empty()) {
    intensity_measure = kDemoMeasure;
    said.append(" --intensity-measure ").append(intensity_measure);
  }
  if (!down_margin) {
    down_margin = kDemoDownMargin;
    said.append(" --down-margin ").append(format_number(kDemoDownMargin));
  }
  if (!down_dwell_s) {
    down_dwell_s = kDemoDownDwellS;
    said.append(" --down-dwell ").append(format_number(kDemoDownDwellS));
  }
  return said;
}

}  // namespace slamadapt::cli
