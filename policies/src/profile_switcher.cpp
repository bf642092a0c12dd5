#include "slamadapt/policies/profile_switcher.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace slamadapt::policies {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite_non_negative(double x) { return std::isfinite(x) && x >= 0.0; }

std::string strip_last_newline(std::string text) {
  if (!text.empty()) text.pop_back();
  return text;
}

// s_X <= margin * M_X, where a NaN statistic (nothing measured) is covered by every bound.
bool component_covered(double s, double bound, double margin) {
  return std::isnan(s) || s <= margin * bound;
}

// Worst-component coverage ratio M_X / s_X (inf when s_X is 0 or NaN): the larger, the more of the
// divergence the profile's bound covers.
double coverage(const MsBound& bound, const Divergence& s) {
  auto ratio = [](double m, double x) {
    if (std::isnan(x) || x <= 0.0) return std::numeric_limits<double>::infinity();
    return m / x;
  };
  return std::min(ratio(bound.intensity, s.intensity), ratio(bound.depth, s.depth));
}

// Appends e to out.events: update() emits at most two (envelope status, then one switch).
void emit(SwitchDecision& out, const SwitchEvent& e) {
  if (out.event_count < static_cast<int>(out.events.size())) out.events[out.event_count++] = e;
}

}  // namespace

const char* to_string(SwitchCost cost) {
  switch (cost) {
    case SwitchCost::kLive: return "live";
    case SwitchCost::kResample: return "resample";
    case SwitchCost::kReinit: return "reinit";
  }
  return "unknown";
}

const char* to_string(CostMetric cost) {
  switch (cost) {
    case CostMetric::kTimePerFrame: return "time";
    case CostMetric::kEnergyPerFrame: return "energy";
  }
  return "unknown";
}

std::optional<CostMetric> parse_cost_metric(std::string_view name) {
  if (name == "time") return CostMetric::kTimePerFrame;
  if (name == "energy") return CostMetric::kEnergyPerFrame;
  return std::nullopt;
}

const char* to_string(SwitchReason reason) {
  switch (reason) {
    case SwitchReason::kBoundExceeded: return "bound_exceeded";
    case SwitchReason::kCalm: return "calm";
    case SwitchReason::kOutOfEnvelope: return "out_of_envelope";
    case SwitchReason::kBackInEnvelope: return "back_in_envelope";
    case SwitchReason::kForced: return "forced";
    case SwitchReason::kReleased: return "released";
    case SwitchReason::kTargetsChanged: return "targets_changed";
    case SwitchReason::kNoEligibleProfile: return "no_eligible_profile";
  }
  return "unknown";
}

void ApplicationTargets::validate() const {
  std::ostringstream out;
  if (!(max_ate_m > 0.0)) {
    out << "ApplicationTargets.max_ate_m = " << max_ate_m << ": must be > 0 (inf: no target)\n";
  }
  if (!(frame_budget_ms > 0.0)) {
    out << "ApplicationTargets.frame_budget_ms = " << frame_budget_ms
        << ": must be > 0 (inf: no budget)\n";
  }
  if (std::string text = strip_last_newline(out.str()); !text.empty()) {
    if (text.back() == '\n') text.pop_back();
    throw std::invalid_argument("invalid application targets:\n" + text);
  }
}

void SwitcherOptions::validate() const {
  std::ostringstream out;
  out << statistic_spec().problems("SwitcherOptions");
  if (!(down_margin > 0.0 && down_margin <= 1.0)) {
    out << "SwitcherOptions.down_margin = " << down_margin << ": must be in (0, 1]\n";
  }
  if (!finite_non_negative(down_dwell_s)) {
    out << "SwitcherOptions.down_dwell_s = " << down_dwell_s << ": must be finite and >= 0\n";
  }
  if (!(finite_non_negative(down_dwell_reinit_s) && down_dwell_reinit_s >= down_dwell_s)) {
    out << "SwitcherOptions.down_dwell_reinit_s = " << down_dwell_reinit_s
        << ": must be finite and >= down_dwell_s\n";
  }
  if (!finite_non_negative(min_dwell_s)) {
    out << "SwitcherOptions.min_dwell_s = " << min_dwell_s << ": must be finite and >= 0\n";
  }
  if (std::string text = strip_last_newline(out.str()); !text.empty()) {
    if (text.back() == '\n') text.pop_back();
    throw std::invalid_argument("invalid profile switcher options:\n" + text);
  }
}

ProfileSwitcher::ProfileSwitcher(std::vector<ProfilePoint> profiles, ApplicationTargets targets,
                                 SwitcherOptions options, std::optional<std::size_t> initial)
    : profiles_(std::move(profiles)),
      targets_(targets),
      options_(options),
      // An invalid spec is reported with every other problem below; the tracker is never used then.
      tracker_(options.statistic_spec().problems("").empty() ? options.statistic_spec()
                                                            : StatisticSpec{}) {
  std::ostringstream problems;
  if (profiles_.empty()) problems << "no profiles\n";
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    const ProfilePoint& p = profiles_[i];
    auto check = [&](const char* field, double value) {
      if (!finite_non_negative(value)) {
        problems << "profile " << i << " '" << p.name << "': " << field << " = " << value
                 << ": must be finite and >= 0\n";
      }
    };
    check("ms_bound.intensity", p.ms_bound.intensity);
    check("ms_bound.depth", p.ms_bound.depth);
    check("metrics.ate_m", p.metrics.ate_m);
    check("metrics.time_per_frame_ms", p.metrics.time_per_frame_ms);
    if (p.metrics.energy_j_per_frame) check("metrics.energy_j_per_frame", *p.metrics.energy_j_per_frame);
    if (p.metrics.memory_mb) check("metrics.memory_mb", *p.metrics.memory_mb);
  }
  const auto collect = [&](const auto& part) {
    try {
      part.validate();
    } catch (const std::invalid_argument& e) {
      problems << e.what() << '\n';
    }
  };
  collect(targets_);
  collect(options_);
  if (initial && *initial >= profiles_.size()) {
    problems << "initial profile index " << *initial << ": out of range (" << profiles_.size()
             << " profiles)\n";
  }
  if (const std::string text = problems.str(); !text.empty()) {
    throw std::invalid_argument("invalid profile switcher set-up:\n" + strip_last_newline(text));
  }
  const std::size_t n = profiles_.size();
  costs_.assign(n * n, SwitchCost::kLive);
  calm_since_s_.assign(n, kNaN);
  statistic_ = Divergence{kNaN, kNaN};
  recompute_eligibility();
  if (initial) {
    active_ = *initial;
  } else {
    active_ = best_for(statistic_);
  }
}

void ProfileSwitcher::recompute_eligibility() {
  eligible_.assign(profiles_.size(), false);
  bool any = false;
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    eligible_[i] = meets_targets(profiles_[i].metrics, targets_);
    any = any || eligible_[i];
  }
  none_eligible_ = !any;
  if (none_eligible_) eligible_.assign(profiles_.size(), true);
}

bool ProfileSwitcher::cheaper(std::size_t a, std::size_t b) const {
  const ProfileMetrics& ma = profiles_[a].metrics;
  const ProfileMetrics& mb = profiles_[b].metrics;
  if (options_.cost == CostMetric::kEnergyPerFrame) {
    const bool ha = ma.energy_j_per_frame.has_value();
    const bool hb = mb.energy_j_per_frame.has_value();
    if (ha && hb && *ma.energy_j_per_frame != *mb.energy_j_per_frame) {
      return *ma.energy_j_per_frame < *mb.energy_j_per_frame;
    }
    if (ha != hb) return ha;  // measured energy sorts before unknown energy
  }
  if (ma.time_per_frame_ms != mb.time_per_frame_ms) {
    return ma.time_per_frame_ms < mb.time_per_frame_ms;
  }
  return a < b;  // file order breaks ties
}

bool ProfileSwitcher::covers(std::size_t index, const Divergence& s, double margin) const {
  const MsBound& m = profiles_[index].ms_bound;
  return component_covered(s.intensity, m.intensity, margin) &&
         component_covered(s.depth, m.depth, margin);
}

std::optional<std::size_t> ProfileSwitcher::cheapest_covering(const Divergence& s) const {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    if (!eligible_[i] || !covers(i, s, 1.0)) continue;
    if (!best || cheaper(i, *best)) best = i;
  }
  return best;
}

std::size_t ProfileSwitcher::most_robust(const Divergence& s) const {
  std::optional<std::size_t> best;
  double best_coverage = 0.0;
  double best_sum = 0.0;
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    if (!eligible_[i]) continue;
    const MsBound& m = profiles_[i].ms_bound;
    const double c = coverage(m, s);
    const double sum = m.intensity + m.depth;
    const bool better = !best || c > best_coverage ||
                        (c == best_coverage && (sum > best_sum || (sum == best_sum && cheaper(i, *best))));
    if (better) {
      best = i;
      best_coverage = c;
      best_sum = sum;
    }
  }
  return best.value_or(0);  // eligible_ is never all false (recompute_eligibility)
}

std::size_t ProfileSwitcher::best_for(const Divergence& s) const {
  if (const auto c = cheapest_covering(s)) return *c;
  return most_robust(s);
}

SwitchEvent ProfileSwitcher::make_event(double t_s, SwitchReason reason, std::size_t to) const {
  SwitchEvent e;
  e.t_s = t_s;
  e.reason = reason;
  e.from = active_;
  e.to = to;
  e.switched = to != active_;
  e.cost = e.switched ? costs_[active_ * profiles_.size() + to] : SwitchCost::kLive;
  e.statistic = statistic_;
  e.from_bound = profiles_[active_].ms_bound;
  e.to_bound = profiles_[to].ms_bound;
  e.time_in_from_s = has_switched_ ? t_s - last_switch_t_s_ : (has_time_ ? t_s - first_t_s_ : 0.0);
  return e;
}

void ProfileSwitcher::apply_switch(SwitchEvent& event, double t_s) {
  if (!event.switched) return;
  active_ = event.to;
  has_switched_ = true;
  last_switch_t_s_ = t_s;
  ++switch_count_;
  std::fill(calm_since_s_.begin(), calm_since_s_.end(), kNaN);
}

SwitchDecision ProfileSwitcher::update(double t_s, const Divergence& kept_frame_divergence) {
  SwitchDecision out;
  restart_clocks(t_s);
  statistic_ = tracker_.push(kept_frame_divergence);
  const Divergence& s = statistic_;
  const std::optional<std::size_t> covering = cheapest_covering(s);
  const bool now_out = !covering.has_value();
  const bool dwell_ok = !has_switched_ || t_s - last_switch_t_s_ >= options_.min_dwell_s;

  const bool switched_now = update_envelope(t_s, now_out, dwell_ok, out);
  if (!forced_ && !switched_now) {
    if (!covers(active_, s, 1.0)) {
      climb(t_s, covering, dwell_ok, out);
    } else {
      step_down(t_s, dwell_ok, out);
    }
  }

  out.active = active_;
  for (int i = 0; i < out.event_count; ++i) {
    if (out.events[static_cast<std::size_t>(i)].switched) {
      out.switched = true;
      out.cost = out.events[static_cast<std::size_t>(i)].cost;
    }
  }
  out.statistic = statistic_;
  out.out_of_envelope = out_of_envelope_;
  out.forced = forced_;
  return out;
}

void ProfileSwitcher::restart_clocks(double t_s) {
  if (!has_time_) {
    has_time_ = true;
    first_t_s_ = t_s;
  }
  // Time running backwards (a restarted source) restarts the dwell clocks.
  if (has_switched_ && t_s < last_switch_t_s_) last_switch_t_s_ = t_s;
  for (double& since : calm_since_s_) {
    if (!std::isnan(since) && t_s < since) since = t_s;
  }
}

bool ProfileSwitcher::update_envelope(double t_s,
                                      bool now_out,
                                      bool dwell_ok,
                                      SwitchDecision& out) {
  if (now_out && !out_of_envelope_) {
    out_of_envelope_ = true;
    const std::size_t robust = most_robust(statistic_);
    if (!forced_ && robust != active_ && dwell_ok) {
      SwitchEvent e = make_event(t_s, SwitchReason::kOutOfEnvelope, robust);
      apply_switch(e, t_s);
      emit(out, e);
      return true;
    }
    emit(out, make_event(t_s, SwitchReason::kOutOfEnvelope, active_));
  } else if (!now_out && out_of_envelope_) {
    out_of_envelope_ = false;
    emit(out, make_event(t_s, SwitchReason::kBackInEnvelope, active_));
  }
  return false;
}

void ProfileSwitcher::climb(double t_s,
                            const std::optional<std::size_t>& covering,
                            bool dwell_ok,
                            SwitchDecision& out) {
  // Out of the active bound: climb (or, out of envelope, move to the most robust).
  const bool now_out = !covering.has_value();
  const std::size_t target = now_out ? most_robust(statistic_) : *covering;
  std::fill(calm_since_s_.begin(), calm_since_s_.end(), kNaN);
  if (target == active_) return;
  if (dwell_ok) {
    SwitchEvent e = make_event(
        t_s, now_out ? SwitchReason::kOutOfEnvelope : SwitchReason::kBoundExceeded, target);
    apply_switch(e, t_s);
    emit(out, e);
  } else {
    out.held_by_dwell = true;
  }
}

void ProfileSwitcher::step_down(double t_s, bool dwell_ok, SwitchDecision& out) {
  const std::optional<std::size_t> down = calm_target(t_s);
  if (!down) return;
  if (dwell_ok) {
    SwitchEvent e = make_event(t_s, SwitchReason::kCalm, *down);
    e.calm_s = t_s - calm_since_s_[*down];
    apply_switch(e, t_s);
    emit(out, e);
  } else {
    out.held_by_dwell = true;
  }
}

std::optional<std::size_t> ProfileSwitcher::calm_target(double t_s) {
  // Inside the active bound: track how long s has been well inside each cheaper profile.
  std::optional<std::size_t> down;
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    const bool candidate = i != active_ && eligible_[i] && cheaper(i, active_);
    if (!candidate || !covers(i, statistic_, options_.down_margin)) {
      calm_since_s_[i] = kNaN;
      continue;
    }
    if (std::isnan(calm_since_s_[i])) calm_since_s_[i] = t_s;
    const double dwell = costs_[active_ * profiles_.size() + i] == SwitchCost::kReinit
                             ? options_.down_dwell_reinit_s
                             : options_.down_dwell_s;
    if (t_s - calm_since_s_[i] >= dwell && (!down || cheaper(i, *down))) {
      down = i;
    }
  }
  return down;
}

void ProfileSwitcher::set_switch_costs(std::vector<SwitchCost> costs) {
  const std::size_t n = profiles_.size();
  if (costs.size() != n * n) {
    throw std::invalid_argument("switch costs: expected " + std::to_string(n * n) +
                                " entries (n x n, n = " + std::to_string(n) + "), got " +
                                std::to_string(costs.size()));
  }
  costs_ = std::move(costs);
}

SwitchCost ProfileSwitcher::switch_cost(std::size_t from, std::size_t to) const {
  const std::size_t n = profiles_.size();
  if (from >= n || to >= n) throw std::out_of_range("switch_cost: profile index out of range");
  return costs_[from * n + to];
}

SwitchEvent ProfileSwitcher::force(std::size_t index, double t_s) {
  if (index >= profiles_.size()) {
    throw std::out_of_range("force: profile index " + std::to_string(index) + " out of range (" +
                            std::to_string(profiles_.size()) + " profiles)");
  }
  forced_ = true;
  SwitchEvent e = make_event(t_s, SwitchReason::kForced, index);
  apply_switch(e, t_s);
  return e;
}

std::optional<SwitchEvent> ProfileSwitcher::release(double t_s) {
  if (!forced_) return std::nullopt;
  forced_ = false;
  if (eligible_[active_]) {
    return make_event(t_s, SwitchReason::kReleased, active_);
  }
  SwitchEvent e = make_event(t_s, SwitchReason::kReleased, best_for(statistic_));
  apply_switch(e, t_s);
  return e;
}

std::vector<SwitchEvent> ProfileSwitcher::set_targets(const ApplicationTargets& targets,
                                                      double t_s) {
  targets.validate();
  targets_ = targets;
  recompute_eligibility();
  std::vector<SwitchEvent> events;
  if (none_eligible_) events.push_back(make_event(t_s, SwitchReason::kNoEligibleProfile, active_));
  if (!forced_ && !eligible_[active_]) {
    SwitchEvent e = make_event(t_s, SwitchReason::kTargetsChanged, best_for(statistic_));
    apply_switch(e, t_s);
    events.push_back(e);
  }
  return events;
}

std::optional<std::size_t> ProfileSwitcher::find(const std::string& name) const {
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    if (profiles_[i].name == name) return i;
  }
  return std::nullopt;
}

}  // namespace slamadapt::policies
