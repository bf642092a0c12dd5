#include "slamadapt/policies/frame_gate.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace slamadapt::policies {
namespace {

double clamp01(double x, double nan_value) {
  if (std::isnan(x)) return nan_value;
  return std::clamp(x, 0.0, 1.0);
}

bool finite_non_negative(double x) { return std::isfinite(x) && x >= 0.0; }

}  // namespace

const char* to_string(GateReason reason) {
  switch (reason) {
    case GateReason::kFirstFrame: return "first_frame";
    case GateReason::kPaused: return "paused";
    case GateReason::kIntensity: return "intensity";
    case GateReason::kDepth: return "depth";
    case GateReason::kGap: return "gap";
    case GateReason::kBelowThreshold: return "below_threshold";
  }
  return "unknown";
}

std::string GateOptions::validate() const {
  std::ostringstream out;
  auto range = [&](const char* lo_name, double lo, const char* hi_name, double hi) {
    if (!finite_non_negative(lo)) {
      out << "GateOptions." << lo_name << " = " << lo << ": must be finite and >= 0\n";
    }
    if (!finite_non_negative(hi)) {
      out << "GateOptions." << hi_name << " = " << hi << ": must be finite and >= 0\n";
    }
    if (finite_non_negative(lo) && finite_non_negative(hi) && lo > hi) {
      out << "GateOptions." << lo_name << " = " << lo << " > " << hi_name << " = " << hi
          << ": the minimum must not exceed the maximum\n";
    }
  };
  range("tau_min_intensity", tau_min_intensity, "tau_max_intensity", tau_max_intensity);
  range("tau_min_depth", tau_min_depth, "tau_max_depth", tau_max_depth);
  if (!(std::isfinite(gamma) && gamma > 0.0)) {
    out << "GateOptions.gamma = " << gamma << ": must be finite and > 0\n";
  }
  if (law == ThresholdLaw::kCustom && !custom_law) {
    out << "GateOptions.custom_law: must be set when law is kCustom\n";
  }
  if (!finite_non_negative(backlog_weight)) {
    out << "GateOptions.backlog_weight = " << backlog_weight << ": must be finite and >= 0\n";
  }
  if (!(kappa > 0.0 && kappa <= 1.0)) {
    out << "GateOptions.kappa = " << kappa << ": must be in (0, 1]\n";
  }
  if (!(std::isfinite(max_gap_s) && max_gap_s > 0.0)) {
    out << "GateOptions.max_gap_s = " << max_gap_s << ": must be finite and > 0\n";
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  return text;
}

GateDecision compute_thresholds(const GateOptions& options, double state_of_charge, double backlog,
                                const MsBound& active_bound) {
  const double b = clamp01(state_of_charge, 0.0);
  const double q = clamp01(backlog, 1.0);
  double battery_pressure = 0.0;
  switch (options.law) {
    case ThresholdLaw::kPower: battery_pressure = std::pow(1.0 - b, options.gamma); break;
    case ThresholdLaw::kLinear: battery_pressure = 1.0 - b; break;
    case ThresholdLaw::kConstant: battery_pressure = 0.0; break;
    case ThresholdLaw::kCustom:
      battery_pressure = options.custom_law ? clamp01(options.custom_law(b), 1.0) : 1.0;
      break;
  }
  GateDecision d;
  d.pressure = std::clamp(battery_pressure + options.backlog_weight * q, 0.0, 1.0);
  d.uncapped.intensity =
      options.tau_min_intensity + (options.tau_max_intensity - options.tau_min_intensity) * d.pressure;
  d.uncapped.depth =
      options.tau_min_depth + (options.tau_max_depth - options.tau_min_depth) * d.pressure;
  d.thresholds = d.uncapped;
  // A NaN or negative bound is treated as 0 (keep everything): the safe side for tracking.
  auto cap_of = [&](double bound) {
    if (std::isnan(bound) || bound < 0.0) return 0.0;
    return options.kappa * bound;  // +inf stays +inf: no cap
  };
  const double cap_i = cap_of(active_bound.intensity);
  const double cap_d = cap_of(active_bound.depth);
  if (d.thresholds.intensity > cap_i) {
    d.thresholds.intensity = cap_i;
    d.capped_intensity = true;
  }
  if (d.thresholds.depth > cap_d) {
    d.thresholds.depth = cap_d;
    d.capped_depth = true;
  }
  return d;
}

FrameGate::FrameGate(GateOptions options) : options_(std::move(options)) {
  if (const std::string problems = options_.validate(); !problems.empty()) {
    throw std::invalid_argument("invalid frame gate options:\n" + problems);
  }
}

GateDecision FrameGate::decide(const GateInput& input) {
  GateDecision d = compute_thresholds(options_, input.state_of_charge, input.backlog,
                                      input.active_bound);
  // A NaN time cannot be compared: it is treated like a clock jump (kept, restarts the gap clock).
  const bool first = !has_kept_ || std::isnan(input.t_s) || input.t_s < last_kept_t_s_;
  d.gap_s = first ? 0.0 : input.t_s - last_kept_t_s_;
  if (first) {
    d.keep = true;
    d.reason = GateReason::kFirstFrame;
  } else if (paused_) {
    d.keep = true;
    d.reason = GateReason::kPaused;
  } else if (input.divergence.intensity >= d.thresholds.intensity) {
    d.keep = true;
    d.reason = GateReason::kIntensity;
  } else if (input.divergence.depth >= d.thresholds.depth) {
    d.keep = true;
    d.reason = GateReason::kDepth;
  } else if (d.gap_s > options_.max_gap_s) {
    d.keep = true;
    d.reason = GateReason::kGap;
  } else {
    d.keep = false;
    d.reason = GateReason::kBelowThreshold;
  }
  if (d.keep) {
    has_kept_ = true;
    last_kept_t_s_ = std::isnan(input.t_s) ? last_kept_t_s_ : input.t_s;
  }
  return d;
}

}  // namespace slamadapt::policies
