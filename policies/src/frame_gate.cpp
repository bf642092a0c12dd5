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
    case GateReason::kEveryFrame: return "every_frame";
    case GateReason::kFixedRateKeep: return "fixed_rate_keep";
    case GateReason::kFixedRate: return "fixed_rate";
    case GateReason::kMotion: return "motion";
    case GateReason::kTrackingGuard: return "tracking_guard";
    case GateReason::kBudgetThrottle: return "budget_throttle";
  }
  return "unknown";
}

void GateOptions::validate() const {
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
  if (keep_every < 1) out << "GateOptions.keep_every = " << keep_every << ": must be >= 1\n";
  if (keep_phase < 0 || keep_phase >= std::max(keep_every, 1)) {
    out << "GateOptions.keep_phase = " << keep_phase << ": must be in [0, keep_every)\n";
  }
  if (!(std::isfinite(max_gap_s) && max_gap_s > 0.0)) {
    out << "GateOptions.max_gap_s = " << max_gap_s << ": must be finite and > 0\n";
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  if (!text.empty()) throw std::invalid_argument("invalid frame gate options:\n" + text);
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

FrameGate::FrameGate(GateOptions options)
    : options_((options.validate(), std::move(options))),
      budget_(options_.budget),
      guard_(options_.guard) {}

const char* to_string(ThresholdLaw law) {
  switch (law) {
    case ThresholdLaw::kPower: return "power";
    case ThresholdLaw::kLinear: return "linear";
    case ThresholdLaw::kConstant: return "constant";
    case ThresholdLaw::kCustom: return "custom";
  }
  return "unknown";
}

std::optional<ThresholdLaw> parse_threshold_law(std::string_view name) {
  for (const ThresholdLaw law : {ThresholdLaw::kPower, ThresholdLaw::kLinear, ThresholdLaw::kConstant}) {
    if (name == to_string(law)) return law;
  }
  return std::nullopt;
}

const char* to_string(GateMode mode) {
  switch (mode) {
    case GateMode::kDivergence: return "divergence";
    case GateMode::kEveryFrame: return "every";
    case GateMode::kFixedRate: return "fixed";
    case GateMode::kBudget: return "budget";
  }
  return "unknown";
}

// kBudget: the keep budget decides on the measure, the tracking guard may force or lower tau.
void FrameGate::decide_budget(const GateInput& input, bool first, GateDecision& d) {
  if (first) budget_.reset();  // the budget's own first-frame rule keeps it
  const GuardAdvice advice = options_.tracking_guard ? guard_.advise() : GuardAdvice{};
  BudgetInput in;
  in.measure = input.measure;
  in.state_of_charge = input.state_of_charge;
  in.backlog = input.backlog;
  in.force_keep = advice.force_keep;
  in.tau_scale = advice.tau_scale;
  const BudgetDecision b = budget_.decide(in);
  d.keep = b.keep;
  d.budget_tau = b.tau;
  d.budget_keep_fraction = b.keep_fraction;
  d.budget_level = b.level;
  switch (b.reason) {
    case BudgetReason::kFirstFrame: d.reason = GateReason::kFirstFrame; break;
    case BudgetReason::kForced: d.reason = GateReason::kTrackingGuard; break;
    case BudgetReason::kThreshold: d.reason = GateReason::kMotion; break;
    case BudgetReason::kMaxGap: d.reason = GateReason::kGap; break;
    case BudgetReason::kThrottle: d.reason = GateReason::kBudgetThrottle; break;
    case BudgetReason::kBelowThreshold:
    case BudgetReason::kUnmeasured: d.reason = GateReason::kBelowThreshold; break;
  }
  if (d.keep && advice.tau_scale < 1.0 && d.reason == GateReason::kMotion) {
    d.reason = GateReason::kTrackingGuard;  // kept because the guard lowered tau
  }
}

GateDecision FrameGate::decide(const GateInput& input) {
  GateDecision d = compute_thresholds(options_, input.state_of_charge, input.backlog,
                                      input.active_bound);
  // A NaN time cannot be compared: it is treated like a clock jump (kept, restarts the gap clock).
  const bool first = !has_kept_ || std::isnan(input.t_s) || input.t_s < last_kept_t_s_;
  d.gap_s = first ? 0.0 : input.t_s - last_kept_t_s_;
  if (options_.mode == GateMode::kFixedRate && !paused_) {
    // The throttle is a rule on positions only (a phase P > 0 starts at frame P, not at the first).
    d.keep = input.sequence % static_cast<std::uint64_t>(options_.keep_every) ==
             static_cast<std::uint64_t>(options_.keep_phase);
    d.reason = d.keep ? GateReason::kFixedRateKeep : GateReason::kFixedRate;
  } else if (options_.mode == GateMode::kBudget && !paused_) {
    decide_budget(input, first, d);
  } else if (first) {
    d.keep = true;
    d.reason = GateReason::kFirstFrame;
  } else if (paused_) {
    d.keep = true;
    d.reason = GateReason::kPaused;
  } else if (options_.mode == GateMode::kEveryFrame) {
    d.keep = true;
    d.reason = GateReason::kEveryFrame;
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
