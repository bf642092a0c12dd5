#include "slamadapt/policies/keep_budget.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace slamadapt::policies {
namespace {

bool in_open_closed_unit(double x) { return x > 0.0 && x <= 1.0; }
bool in_unit(double x) { return x >= 0.0 && x <= 1.0; }

}  // namespace

const char* to_string(BudgetReason reason) {
  switch (reason) {
    case BudgetReason::kFirstFrame:
      return "first_frame";
    case BudgetReason::kForced:
      return "forced";
    case BudgetReason::kThreshold:
      return "threshold";
    case BudgetReason::kMaxGap:
      return "max_gap";
    case BudgetReason::kThrottle:
      return "throttle";
    case BudgetReason::kBelowThreshold:
      return "below_threshold";
    case BudgetReason::kUnmeasured:
      return "unmeasured";
  }
  return "unknown";
}

void KeepBudgetOptions::validate() const {
  std::ostringstream out;
  auto field = [&](const char* name, double value, const char* what) {
    out << "KeepBudgetOptions." << name << " = " << value << ": " << what << "\n";
  };
  if (!in_open_closed_unit(keep_fraction))
    field("keep_fraction", keep_fraction, "must be in (0, 1]");
  if (!in_open_closed_unit(battery_knee)) field("battery_knee", battery_knee, "must be in (0, 1]");
  if (!in_open_closed_unit(battery_min_scale)) {
    field("battery_min_scale", battery_min_scale, "must be in (0, 1]");
  }
  if (!in_unit(unknown_state_of_charge)) {
    field("unknown_state_of_charge", unknown_state_of_charge, "must be in [0, 1]");
  }
  if (!in_unit(backlog_weight)) field("backlog_weight", backlog_weight, "must be in [0, 1]");
  if (!in_open_closed_unit(min_budget_scale)) {
    field("min_budget_scale", min_budget_scale, "must be in (0, 1]");
  }
  if (!in_open_closed_unit(gain)) field("gain", gain, "must be in (0, 1]");
  if (!(std::isfinite(warmup_gain) && warmup_gain >= 0.0)) {
    field("warmup_gain", warmup_gain, "must be finite and >= 0");
  }
  const bool min_ok = std::isfinite(tau_min) && tau_min > 0.0;
  const bool max_ok = tau_max > 0.0;  // +inf allowed; NaN fails
  if (!min_ok) field("tau_min", tau_min, "must be finite and > 0");
  if (!max_ok) field("tau_max", tau_max, "must be > 0 (+inf allowed)");
  if (min_ok && max_ok && !(tau_min < tau_max)) {
    out << "KeepBudgetOptions.tau_min = " << tau_min << " >= tau_max = " << tau_max
        << ": the minimum must be below the maximum\n";
  }
  if (!std::isnan(tau_initial) &&
      !(std::isfinite(tau_initial) && tau_initial >= tau_min && tau_initial <= tau_max)) {
    field("tau_initial",
          tau_initial,
          "must be NaN (from the first measure) or in [tau_min, tau_max]");
  }
  if (max_gap_frames < 1) field("max_gap_frames", max_gap_frames, "must be >= 1");
  if (path_window_frames < 1) field("path_window_frames", path_window_frames, "must be >= 1");
  if (!(std::isfinite(path_trim_gain) && path_trim_gain >= 0.0 && path_trim_gain <= 1.0)) {
    field("path_trim_gain", path_trim_gain, "must be in [0, 1]");
  }
  if (!(std::isfinite(max_step_weight) && max_step_weight > 0.0)) {
    field("max_step_weight", max_step_weight, "must be finite and > 0");
  }
  if (rule != BudgetRule::kThreshold && rule != BudgetRule::kPath) {
    field("rule", double(int(rule)), "must be kThreshold or kPath");
  }
  if (!(std::isfinite(max_gap_periods) && max_gap_periods >= 1.0)) {
    field("max_gap_periods", max_gap_periods, "must be finite and >= 1");
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  if (!text.empty()) throw std::invalid_argument("invalid keep budget options:\n" + text);
}

double keep_fraction_for_rate(double slam_rate_hz, double stream_rate_hz) {
  std::ostringstream out;
  if (!(std::isfinite(slam_rate_hz) && slam_rate_hz > 0.0)) {
    out << "slam_rate_hz = " << slam_rate_hz << ": must be finite and > 0";
  }
  if (!(std::isfinite(stream_rate_hz) && stream_rate_hz > 0.0)) {
    if (!out.str().empty()) out << "\n";
    out << "stream_rate_hz = " << stream_rate_hz << ": must be finite and > 0";
  }
  if (!out.str().empty()) throw std::invalid_argument("invalid keep rate:\n" + out.str());
  return std::min(1.0, slam_rate_hz / stream_rate_hz);
}

KeepBudget::KeepBudget(const KeepBudgetOptions& options) : options_(options) {
  options_.validate();
  restart();
}

double KeepBudget::effective_keep_fraction(double state_of_charge, double backlog) const noexcept {
  const KeepBudgetOptions& o = options_;
  const double b = (std::isnan(state_of_charge) || state_of_charge < 0.0)
                       ? o.unknown_state_of_charge
                       : std::min(state_of_charge, 1.0);
  const double q = std::isnan(backlog) ? 1.0 : std::clamp(backlog, 0.0, 1.0);
  const double s =
      o.battery_min_scale + (1.0 - o.battery_min_scale) * std::min(1.0, b / o.battery_knee);
  const double f = o.keep_fraction * s * (1.0 - o.backlog_weight * q);
  return std::clamp(f, o.min_budget_scale * o.keep_fraction, 1.0);
}

bool KeepBudget::set_keep_fraction(double keep_fraction) noexcept {
  if (!in_open_closed_unit(keep_fraction)) return false;
  options_.keep_fraction = keep_fraction;
  return true;
}

void KeepBudget::reset() noexcept {
  has_kept_ = false;
  gap_frames_ = 0;
  gap_max_measure_ = 0.0;
  throttle_valid_ = false;
  throttle_credit_ = 0.0;
  path_ = 0.0;
}

void KeepBudget::restart() noexcept {
  reset();
  tau_known_ = options_.rule == BudgetRule::kThreshold && !std::isnan(options_.tau_initial);
  log_tau_ = tau_known_ ? std::log(options_.tau_initial) : 0.0;  // kPath: ln lambda = 0
  frames_ = kept_ = charged_ = charged_kept_ = 0;
  mean_step_ = 0.0;
  steps_ = 0;
}

double KeepBudget::tau() const noexcept {
  return tau_known_ ? std::exp(log_tau_) : std::numeric_limits<double>::quiet_NaN();
}

BudgetDecision KeepBudget::decide(const BudgetInput& input) noexcept {
  const KeepBudgetOptions& o = options_;
  BudgetDecision d;
  d.keep_fraction = effective_keep_fraction(input.state_of_charge, input.backlog);
  const double f = d.keep_fraction;
  d.max_gap_frames = std::min<std::int64_t>(
      o.max_gap_frames, static_cast<std::int64_t>(std::ceil(o.max_gap_periods / f - 1e-9)));
  d.max_gap_frames = std::max<std::int64_t>(d.max_gap_frames, 1);
  ++frames_;
  if (o.rule == BudgetRule::kPath) return decide_path(input, d);

  const double m = input.measure;
  const bool measured = !std::isnan(m) && m >= 0.0;
  // The first frame's measure has no reference frame behind it: it sets no scale.
  if (has_kept_ && measured && !tau_known_ && std::isfinite(m) && m > 0.0) {
    tau_known_ = true;
    // A measure against the last kept frame grows with the gap; to keep 1 in 1/F frames tau must
    // sit near the measure of a 1/F-frame gap, about m / F for a measure that grows linearly (a
    // start one frame after a keep). This start cut the warm-up overshoot on 120-240 frame streams.
    log_tau_ = std::clamp(std::log(m) - std::log(f), std::log(o.tau_min), std::log(o.tau_max));
  }
  // NaN or negative: 0, the gate's rule for a bad MS bound (keep rather than drift past it).
  const double cap = (std::isnan(input.tau_cap) || input.tau_cap < 0.0) ? 0.0 : input.tau_cap;
  const double scale = std::isnan(input.tau_scale) ? 1.0 : std::clamp(input.tau_scale, 0.0, 1.0);
  if (tau_known_) d.tau = std::min(std::exp(log_tau_), cap) * scale;

  const bool usable = measured && tau_known_;
  classify_threshold(input, usable, scale, d);
  if (usable) throttle_valid_ = false;
  if (d.charged) charge_threshold(d, cap);
  commit_threshold(d);
  return d;
}

void KeepBudget::classify_threshold(const BudgetInput& input,
                                    bool usable,
                                    double scale,
                                    BudgetDecision& d) noexcept {
  if (!has_kept_) {
    d.keep = true;
    d.reason = BudgetReason::kFirstFrame;
    d.gap_frames = 0;
    return;
  }
  d.gap_frames = gap_frames_ + 1;
  if (input.force_keep) {
    d.keep = true;
    d.reason = BudgetReason::kForced;
    d.charged = options_.charge_forced;
  } else if (usable) {
    const double m = input.measure;
    gap_max_measure_ = std::max(gap_max_measure_, m);
    d.level = m;
    if (m >= d.tau) {
      d.keep = true;
      d.reason = BudgetReason::kThreshold;
    } else if (d.gap_frames >= d.max_gap_frames) {
      d.keep = true;
      d.reason = BudgetReason::kMaxGap;
    } else {
      d.keep = false;
      d.reason = BudgetReason::kBelowThreshold;
    }
    d.charged = scale == 1.0 || options_.charge_forced;
  } else {
    throttle(d);
  }
}

void KeepBudget::throttle(BudgetDecision& d) noexcept {
  const double f = d.keep_fraction;
  // Throttle at F_eff over a run of unmeasured frames, counting the frames already waited since
  // the last kept frame when the run starts.
  if (!throttle_valid_) {
    throttle_valid_ = true;
    throttle_credit_ = static_cast<double>(d.gap_frames - 1) * f;
  }
  throttle_credit_ += f;
  if (throttle_credit_ >= 1.0 - 1e-9 || d.gap_frames >= d.max_gap_frames) {
    d.keep = true;
    d.reason = BudgetReason::kThrottle;
    throttle_credit_ = std::max(0.0, throttle_credit_ - std::floor(throttle_credit_ + 1e-9));
  } else {
    d.keep = false;
    d.reason = BudgetReason::kUnmeasured;
  }
}

void KeepBudget::charge_threshold(const BudgetDecision& d, double cap) noexcept {
  const KeepBudgetOptions& o = options_;
  ++charged_;
  const double g = std::max(o.gain, o.warmup_gain / static_cast<double>(charged_));
  log_tau_ += g * ((d.keep ? 1.0 : 0.0) - d.keep_fraction);
  if (d.reason == BudgetReason::kMaxGap && o.snap_on_max_gap && gap_max_measure_ > 0.0) {
    log_tau_ = std::min(log_tau_, std::log(gap_max_measure_));
  }
  // Anti-windup: tau never sits above what it may be used at.
  const double hi = std::min(o.tau_max, std::max(cap, o.tau_min));
  log_tau_ = std::clamp(log_tau_, std::log(o.tau_min), std::log(hi));
  if (d.keep) ++charged_kept_;
}

void KeepBudget::commit_threshold(const BudgetDecision& d) noexcept {
  if (d.keep) {
    ++kept_;
    has_kept_ = true;
    gap_frames_ = 0;
    gap_max_measure_ = 0.0;
    if (d.reason != BudgetReason::kThrottle) throttle_credit_ = 0.0;
  } else {
    ++gap_frames_;
  }
}

BudgetDecision KeepBudget::decide_path(const BudgetInput& input, BudgetDecision d) noexcept {
  const KeepBudgetOptions& o = options_;
  const double period = 1.0 / d.keep_fraction;  // K_eff
  const double scale = std::isnan(input.tau_scale) ? 1.0 : std::clamp(input.tau_scale, 0.0, 1.0);
  d.tau = period * std::exp(log_tau_) * scale;
  const double m = input.measure;
  const bool measured = !std::isnan(m) && m >= 0.0;
  double w = 1.0;  // an unmeasured step: the throttle's weight
  if (measured && std::isfinite(m)) {
    ++steps_;
    const double rate = 1.0 / static_cast<double>(std::min<std::int64_t>(steps_, o.path_window_frames));
    // The mean learns from the step as weighed (capped), so that rare spikes do not inflate it.
    const double capped = (steps_ > 1 && mean_step_ > 0.0) ? std::min(m, o.max_step_weight * mean_step_) : m;
    mean_step_ += rate * (capped - mean_step_);
    w = mean_step_ > 0.0 ? std::min(m / mean_step_, o.max_step_weight) : 1.0;
  } else if (measured) {
    w = o.max_step_weight;  // +inf: as large as a step can weigh
  }

  if (!has_kept_) {
    d.keep = true;
    d.reason = BudgetReason::kFirstFrame;
    d.gap_frames = 0;
    path_ = 0.0;
  } else {
    d.gap_frames = gap_frames_ + 1;
    path_ += w;
    d.level = path_;
    d.charged = true;
    if (input.force_keep) {
      d.keep = true;
      d.reason = BudgetReason::kForced;
      d.charged = o.charge_forced;
      path_ = o.charge_forced ? std::max(path_ - period, -period) : 0.0;
    } else if (path_ >= d.tau - 1e-9) {
      d.keep = true;
      d.reason = measured ? BudgetReason::kThreshold : BudgetReason::kThrottle;
      path_ = std::min(path_ - d.tau, period);
    } else if (d.gap_frames >= d.max_gap_frames) {
      d.keep = true;
      d.reason = BudgetReason::kMaxGap;
      path_ = 0.0;
    } else {
      d.keep = false;
      d.reason = measured ? BudgetReason::kBelowThreshold : BudgetReason::kUnmeasured;
    }
  }
  if (d.charged) {
    ++charged_;
    if (d.keep) ++charged_kept_;
    // The slow trim of the period (ln lambda, kept in log_tau_): whatever the weights' bias, the
    // kept fraction comes back to F_eff, kept - sum F_eff = (ln lambda_end - ln lambda_start) / g.
    log_tau_ = std::clamp(log_tau_ + o.path_trim_gain * ((d.keep ? 1.0 : 0.0) - d.keep_fraction),
                          -std::log(4.0), std::log(4.0));
  }
  if (d.keep) {
    ++kept_;
    has_kept_ = true;
    gap_frames_ = 0;
  } else {
    ++gap_frames_;
  }
  return d;
}

}  // namespace slamadapt::policies
