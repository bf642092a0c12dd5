// The gate stage's work on one frame: its signature, the comparisons with the reference (the last
// kept frame) and the frame before, the battery, the gate's decision, the switcher on a keep, the
// decision posted and a kept frame handed to the SLAM stage.
#include <cmath>

#include "gate_stage.hpp"
#include "slamadapt/base/output_file.hpp"

namespace slamadapt::runtime::detail {
namespace {

DecisionReason to_decision_reason(policies::GateReason r) {
  switch (r) {
    case policies::GateReason::kFirstFrame: return DecisionReason::kFirstFrame;
    case policies::GateReason::kPaused: return DecisionReason::kGatingPaused;
    case policies::GateReason::kIntensity: return DecisionReason::kIntensityDivergence;
    case policies::GateReason::kDepth: return DecisionReason::kDepthDivergence;
    case policies::GateReason::kGap: return DecisionReason::kMaxGap;
    case policies::GateReason::kBelowThreshold: return DecisionReason::kBelowThreshold;
    case policies::GateReason::kEveryFrame: return DecisionReason::kEveryFrame;
    case policies::GateReason::kFixedRateKeep: return DecisionReason::kFixedRateKeep;
    case policies::GateReason::kFixedRate: return DecisionReason::kFixedRate;
    case policies::GateReason::kMotion: return DecisionReason::kMotion;
    case policies::GateReason::kTrackingGuard: return DecisionReason::kTrackingGuard;
    case policies::GateReason::kBudgetThrottle: return DecisionReason::kBudgetThrottle;
  }
  return DecisionReason::kBelowThreshold;
}

}  // namespace

bool GateStage::begin_frame(const InputEntry& entry, const Frame& frame) {
  if (!screen_stamp(entry, frame)) return false;
  if (!have_first_t_) {
    first_t_s_ = frame.t_s;
    have_first_t_ = true;
  }
  last_t_s_ = frame.t_s;
  if (from_slam_.take_reset_request()) {
    gate_.reset();
    ref_ = -1;
  }
  return true;
}

// Against the reference: what the switcher and the threshold rule judge (the budget's measures
// with SLAM's predicted motion); against the frame before: the consecutive columns and, on the
// path rule, the budget's step.
GateStage::Comparison GateStage::compare(const FrameSignature& sig, const Frame& frame,
                                         FrameDecision& d) {
  Comparison c;
  if (ref_ >= 0) {
    const FrameSignature& ref = signatures_[ref_];
    c.against_reference =
        budget_mode_ ? engine_.divergence(sig, ref, predicted_motion(ref.t_s(), frame.t_s),
                                          ref_measures_)
                     : engine_.divergence(sig, ref);
    const Divergence& dv = c.against_reference;
    if (dv.ok()) {
      if (budget_mode_ && !path_rule_) c.measure = combiner_.combine(budget_values(dv));
      c.reference.intensity = dv.value(options_.intensity_measure).value_or(kNotComputed);
      c.reference.depth = dv.depth_valid ? dv.depth : kNotComputed;
    } else {
      // A size change (or a new layout): no comparable reference; start over.
      gate_.reset();
      ref_ = -1;
    }
  }
  if (prev_ >= 0) {
    const FrameSignature& prev = signatures_[prev_];
    const Divergence dc = engine_.divergence(
        sig, prev, path_rule_ ? predicted_motion(prev.t_s(), frame.t_s) : MotionHint{},
        prev_measures_);
    if (dc.ok()) {
      d.delta_I_consecutive = dc.value(options_.intensity_measure).value_or(kNotComputed);
      d.delta_D_consecutive = dc.depth_valid ? dc.depth : kNotComputed;
      if (path_rule_) {
        // The step from the frame before; the budget adds the steps up (BudgetRule::kPath).
        const auto values = budget_values(dc);
        combiner_.learn(values);
        c.measure = combiner_.combine(values);
      }
      c.consecutive = {d.delta_I_consecutive, d.delta_D_consecutive};
    }
  }
  d.delta_I = c.reference.intensity;
  d.delta_D = c.reference.depth;
  return c;
}

void GateStage::watch_difficulty(const Frame& frame, const FrameDecision& d) {
  const policies::DifficultyLeft left =
      difficulty_->push(d.delta_I_consecutive, d.delta_D_consecutive);
  if (!left.any()) return;
  const policies::DifficultyLimits& limits = options_.difficulty_check.limits;
  for (const bool intensity : {true, false}) {
    if (intensity ? !left.intensity : !left.depth) continue;
    AdaptationEvent e;
    e.kind = EventKind::kProfilesWarning;
    e.t_s = frame.t_s;
    e.frame_index = frame.index;
    e.from_profile = profiles_.names[active_.load()];
    append_format(e.reason,
                  "%s: the stream left the difficulty range its profiles were validated on: %s "
                  "(%s) between consecutive frames, median of the last %zu frames %.4g > the "
                  "recording's largest %.4g; its bounds and metrics may not hold here",
                  options_.difficulty_check.file.c_str(), intensity ? "intensity" : "depth",
                  intensity ? std::string(to_string(options_.intensity_measure)).c_str()
                            : "depth_kl",
                  policies::DifficultyWatch::kWindowFrames,
                  intensity ? left.intensity_median : left.depth_median,
                  intensity ? limits.intensity : limits.depth);
    sink_.post_event(std::move(e));
  }
}

bool GateStage::decide(const InputEntry& entry, const Frame& frame, const Comparison& c, int cur,
                       FrameDecision& d) {
  policies::GateInput in;
  in.t_s = frame.t_s;
  in.sequence = entry.sequence;
  in.divergence = c.reference;
  in.measure = c.measure;
  in.state_of_charge = last_soc_;
  // Offline playback (block_when_full) waits for SLAM, so a full queue is no pressure there: the
  // budget gate would otherwise halve its budget on every offline run.
  in.backlog = (budget_mode_ && options_.block_when_full) ? 0.0 : slam_.backlog();
  in.active_bound = profiles_.profiles[active_.load()].ms_bound;
  if (budget_mode_ && options_.profile_keep_fractions) hold_profile_budget();
  const policies::GateDecision gd = gate_.decide(in);
  last_tau_ = gd.thresholds;
  d.tau_I = gd.thresholds.intensity;
  d.tau_D = gd.thresholds.depth;
  d.gate_measure = path_rule_ ? gd.budget_level : c.measure;
  d.gate_tau = gd.budget_tau;
  d.keep_fraction = gd.budget_keep_fraction;
  d.reason = to_decision_reason(gd.reason);
  RunCounters& counters = sink_.counters();
  if (gd.keep) {
    const bool had_reference = ref_ >= 0;
    ref_ = cur;  // the kept frame's signature is the new reference; never recomputed
    if (budget_mode_ && !path_rule_ && c.against_reference.ok()) {
      combiner_.learn(budget_values(c.against_reference));
    }
    if (options_.switching && had_reference) {
      update_switcher(frame, options_.switcher_stride == policies::DivergenceStride::kKept
                                 ? c.reference
                                 : c.consecutive);
    }
  } else if (d.reason == DecisionReason::kFixedRate) {
    counters.dropped_fixed.fetch_add(1);
  } else {
    counters.dropped_below.fetch_add(1);
  }
  return gd.keep;
}

void GateStage::post_decision(Notice&& n, const InputEntry& entry, std::int64_t t0,
                              double cpu0_ms, std::int64_t waited_ns) {
  FrameDecision& d = n.decision;
  d.active_profile = profiles_.names[active_.load()];
  if (options_.switching) {
    const policies::Divergence s = switcher_->statistic();
    d.switch_stat_I = s.intensity;
    d.switch_stat_D = s.depth;
  }
  d.bound_I = profiles_.profiles[active_.load()].ms_bound.intensity;
  d.bound_D = profiles_.profiles[active_.load()].ms_bound.depth;
  const std::int64_t t1 = steady_ns();
  d.gate_work_ms = ms_between(t0, t1 - waited_ns);
  d.decision_latency_ms = ms_between(entry.arrival_ns, t1);
  d.wall_ns = wall_ns();
  gate_work_hist_->add(d.gate_work_ms);
  gate_cpu_hist_->add(thread_cpu_ms() - cpu0_ms);
  decision_hist_->add(d.decision_latency_ms);
  sink_.post_notice(std::move(n));
}

void GateStage::gate_frame(const InputEntry& entry) {
  const std::int64_t t0 = steady_ns();
  const double cpu0_ms = thread_cpu_ms();
  const Frame& frame = pool_[entry.slot];
  if (!begin_frame(entry, frame)) return;

  Notice n;
  n.kind = Notice::Kind::kDecision;
  FrameDecision& d = n.decision;
  d.t_s = frame.t_s;
  d.index = frame.index;
  d.sequence = entry.sequence;

  int cur = 0;
  while (cur == ref_ || cur == prev_) ++cur;
  FrameSignature& sig = signatures_[cur];
  const DivergenceStatus status = engine_.compute_signature(frame, sig);
  std::int64_t waited_ns = 0;  // waiting for SLAM is not the gate's work
  if (budget_mode_ && options_.block_when_full) {
    const std::int64_t w0 = steady_ns();
    wait_for_slam_reports();
    waited_ns = steady_ns() - w0;
  } else {
    take_slam_reports();
  }
  read_battery(frame.t_s);
  d.battery_soc = last_soc_;

  bool keep = false;
  if (status != DivergenceStatus::kOk) {
    d.reason = DecisionReason::kInvalidFrame;
    sink_.counters().dropped_invalid.fetch_add(1);
  } else {
    const Comparison c = compare(sig, frame, d);
    keep = decide(entry, frame, c, cur, d);
    if (difficulty_) watch_difficulty(frame, d);
  }
  prev_ = cur;
  d.kept = keep;
  post_decision(std::move(n), entry, t0, cpu0_ms, waited_ns);

  if (!keep) {
    pool_.release(entry.slot);
    return;
  }
  sink_.counters().kept.fetch_add(1);
  ++handed_to_slam_;
  slam_.enqueue(SlamEntry{entry.slot, entry.sequence, entry.arrival_ns, active_.load(), frame.t_s,
                          frame.index});
}

}  // namespace slamadapt::runtime::detail
