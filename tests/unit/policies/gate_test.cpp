// Frame gate: keep/drop rules, the threshold law, the kappa cap, pause, and no allocation.
#include "alloc_counter.hpp"  // first: replaces operator new/delete for this program

#include <gtest/gtest.h>

#include <stdexcept>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "slamadapt/policies/frame_gate.hpp"

using slamadapt::test::g_allocations;

namespace slamadapt::policies {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

GateOptions simple_options() {
  GateOptions o;
  o.tau_min_intensity = 0.1;
  o.tau_max_intensity = 0.5;
  o.tau_min_depth = 0.2;
  o.tau_max_depth = 0.6;
  o.gamma = 2.0;
  o.backlog_weight = 0.5;
  o.kappa = 0.5;
  o.max_gap_s = 1.0;
  return o;
}

GateInput input(double t_s, double d_i, double d_d, double b = 1.0, double q = 0.0,
                MsBound bound = {kInf, kInf}) {
  GateInput in;
  in.t_s = t_s;
  in.divergence = {d_i, d_d};
  in.state_of_charge = b;
  in.backlog = q;
  in.active_bound = bound;
  return in;
}

TEST(FrameGate, KeepsFirstFrameWhateverItsDivergence) {
  FrameGate gate(simple_options());
  const GateDecision d = gate.decide(input(0.0, 0.0, 0.0));
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, GateReason::kFirstFrame);
  EXPECT_EQ(d.gap_s, 0.0);
}

TEST(FrameGate, DropsFrameBelowBothThresholdsWithinGap) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(0.0, 0.0, 0.0));
  const GateDecision d = gate.decide(input(0.5, 0.09, 0.19));
  EXPECT_FALSE(d.keep);
  EXPECT_EQ(d.reason, GateReason::kBelowThreshold);
  EXPECT_DOUBLE_EQ(d.thresholds.intensity, 0.1);
  EXPECT_DOUBLE_EQ(d.thresholds.depth, 0.2);
  EXPECT_DOUBLE_EQ(d.gap_s, 0.5);
}

TEST(FrameGate, KeepsFrameWhenIntensityReachesThreshold) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(0.0, 0.0, 0.0));
  const GateDecision d = gate.decide(input(0.1, 0.1, 0.0));
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, GateReason::kIntensity);
}

TEST(FrameGate, KeepsFrameWhenDepthReachesThreshold) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(0.0, 0.0, 0.0));
  const GateDecision d = gate.decide(input(0.1, 0.0, 0.25));
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, GateReason::kDepth);
}

TEST(FrameGate, KeepsFrameWhenGapExceedsLimit) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(10.0, 0.0, 0.0));
  EXPECT_FALSE(gate.decide(input(10.5, 0.0, 0.0)).keep);
  EXPECT_FALSE(gate.decide(input(11.0, 0.0, 0.0)).keep);  // exactly max_gap_s: not more
  const GateDecision d = gate.decide(input(11.01, 0.0, 0.0));
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, GateReason::kGap);
  EXPECT_NEAR(d.gap_s, 1.01, 1e-12);
  // The gap is measured from the last kept frame, so it restarts here.
  EXPECT_FALSE(gate.decide(input(11.5, 0.0, 0.0)).keep);
}

TEST(FrameGate, GapIsMeasuredFromLastKeptFrameNotLastReceived) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(0.0, 0.0, 0.0));
  for (double t = 0.1; t < 0.95; t += 0.1) EXPECT_FALSE(gate.decide(input(t, 0.0, 0.0)).keep);
  EXPECT_TRUE(gate.decide(input(1.05, 0.0, 0.0)).keep);
}

TEST(FrameGate, ThresholdIsTauMinAtFullChargeAndTauMaxWhenEmpty) {
  const GateOptions o = simple_options();
  const GateDecision full = compute_thresholds(o, 1.0, 0.0, {kInf, kInf});
  EXPECT_DOUBLE_EQ(full.thresholds.intensity, 0.1);
  EXPECT_DOUBLE_EQ(full.thresholds.depth, 0.2);
  const GateDecision empty = compute_thresholds(o, 0.0, 0.0, {kInf, kInf});
  EXPECT_DOUBLE_EQ(empty.thresholds.intensity, 0.5);
  EXPECT_DOUBLE_EQ(empty.thresholds.depth, 0.6);
}

TEST(FrameGate, DefaultLawIsPowerOfDischarge) {
  // b = 0.5, gamma = 2: pressure (1 - 0.5)^2 = 0.25; tau_I = 0.1 + 0.4 * 0.25 = 0.2.
  const GateDecision d = compute_thresholds(simple_options(), 0.5, 0.0, {kInf, kInf});
  EXPECT_DOUBLE_EQ(d.pressure, 0.25);
  EXPECT_DOUBLE_EQ(d.thresholds.intensity, 0.2);
  EXPECT_DOUBLE_EQ(d.thresholds.depth, 0.3);
}

TEST(FrameGate, LinearAndConstantLaws) {
  GateOptions o = simple_options();
  o.law = ThresholdLaw::kLinear;
  EXPECT_DOUBLE_EQ(compute_thresholds(o, 0.75, 0.0, {kInf, kInf}).pressure, 0.25);
  o.law = ThresholdLaw::kConstant;
  EXPECT_DOUBLE_EQ(compute_thresholds(o, 0.0, 0.0, {kInf, kInf}).thresholds.intensity, 0.1);
}

TEST(FrameGate, CustomLawIsUsedAndClamped) {
  GateOptions o = simple_options();
  o.law = ThresholdLaw::kCustom;
  o.custom_law = [](double b) { return b < 0.3 ? 7.0 : 0.5; };
  EXPECT_DOUBLE_EQ(compute_thresholds(o, 0.9, 0.0, {kInf, kInf}).thresholds.intensity, 0.3);
  EXPECT_DOUBLE_EQ(compute_thresholds(o, 0.1, 0.0, {kInf, kInf}).thresholds.intensity, 0.5);
}

TEST(FrameGate, BacklogRaisesThreshold) {
  const GateOptions o = simple_options();
  // Full charge, half-full queue: pressure 0.5 * 0.5 = 0.25.
  const GateDecision d = compute_thresholds(o, 1.0, 0.5, {kInf, kInf});
  EXPECT_DOUBLE_EQ(d.pressure, 0.25);
  EXPECT_DOUBLE_EQ(d.thresholds.intensity, 0.2);
  EXPECT_GT(compute_thresholds(o, 1.0, 1.0, {kInf, kInf}).thresholds.intensity,
            d.thresholds.intensity);
}

TEST(FrameGate, CapAtKappaTimesActiveBoundWinsEvenOverTauMin) {
  const GateOptions o = simple_options();
  const GateDecision d = compute_thresholds(o, 0.0, 1.0, {0.4, 0.1});
  EXPECT_DOUBLE_EQ(d.thresholds.intensity, 0.2);  // 0.5 * 0.4
  EXPECT_DOUBLE_EQ(d.thresholds.depth, 0.05);     // 0.5 * 0.1, below tau_min_depth = 0.2
  EXPECT_TRUE(d.capped_intensity);
  EXPECT_TRUE(d.capped_depth);
  EXPECT_DOUBLE_EQ(d.uncapped.intensity, 0.5);
}

TEST(FrameGate, InputWithoutActiveBoundIsNotCapped) {
  FrameGate gate(simple_options());
  GateInput in;
  in.state_of_charge = 0.0;
  const GateDecision d = gate.decide(in);
  EXPECT_FALSE(d.capped_intensity);
  EXPECT_DOUBLE_EQ(d.thresholds.intensity, 0.5);
}

TEST(FrameGate, UnreadableBatteryAndBacklogCountAsWorstCase) {
  const GateOptions o = simple_options();
  const GateDecision d = compute_thresholds(o, kNaN, kNaN, {kInf, kInf});
  EXPECT_DOUBLE_EQ(d.pressure, 1.0);
  // Out-of-range inputs are clamped.
  EXPECT_DOUBLE_EQ(compute_thresholds(o, 1.7, -3.0, {kInf, kInf}).pressure, 0.0);
}

TEST(FrameGate, ThresholdsMonotoneInChargeAndBacklogAndNeverAboveCap) {
  std::mt19937 rng(20261212);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> bound(0.0, 2.0);
  for (const ThresholdLaw law : {ThresholdLaw::kPower, ThresholdLaw::kLinear, ThresholdLaw::kConstant}) {
    GateOptions o = simple_options();
    o.law = law;
    o.gamma = 0.3 + 3.0 * unit(rng);
    for (int k = 0; k < 2000; ++k) {
      const double b1 = unit(rng);
      const double b2 = unit(rng);
      const double q = unit(rng);
      const MsBound m{bound(rng), bound(rng)};
      const GateDecision lo_b = compute_thresholds(o, std::min(b1, b2), q, m);
      const GateDecision hi_b = compute_thresholds(o, std::max(b1, b2), q, m);
      // Lower charge -> threshold at least as high.
      EXPECT_GE(lo_b.thresholds.intensity, hi_b.thresholds.intensity);
      EXPECT_GE(lo_b.thresholds.depth, hi_b.thresholds.depth);
      const GateDecision more_q = compute_thresholds(o, b1, std::min(1.0, q + 0.2), m);
      const GateDecision less_q = compute_thresholds(o, b1, q, m);
      EXPECT_GE(more_q.thresholds.intensity, less_q.thresholds.intensity);
      for (const GateDecision& d : {lo_b, hi_b, more_q}) {
        EXPECT_LE(d.thresholds.intensity, o.kappa * m.intensity);
        EXPECT_LE(d.thresholds.depth, o.kappa * m.depth);
        EXPECT_GE(d.thresholds.intensity, 0.0);
      }
    }
  }
}

TEST(FrameGate, StrictlyHigherThresholdAtLowerChargeWithoutCap) {
  const GateOptions o = simple_options();
  double previous = -1.0;
  for (double b = 1.0; b >= 0.0; b -= 0.125) {
    const double tau = compute_thresholds(o, b, 0.0, {kInf, kInf}).thresholds.intensity;
    if (b < 1.0) {
      EXPECT_GT(tau, previous) << "b = " << b;
    }
    previous = tau;
  }
}

TEST(FrameGate, LowerChargeKeepsFewerFrames) {
  std::mt19937 rng(7);
  std::exponential_distribution<double> divergence(1.0 / 0.15);
  std::vector<double> stream(600);
  for (double& d : stream) d = divergence(rng);
  auto kept_at = [&](double b) {
    FrameGate gate(simple_options());
    int kept = 0;
    for (std::size_t i = 0; i < stream.size(); ++i) {
      kept += gate.decide(input(0.033 * static_cast<double>(i), stream[i], 0.0, b)).keep ? 1 : 0;
    }
    return kept;
  };
  const int full = kept_at(1.0);
  const int half = kept_at(0.5);
  const int low = kept_at(0.1);
  EXPECT_GT(full, half);
  EXPECT_GT(half, low);
}

TEST(FrameGate, PausedKeepsEveryFrameAndResumes) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(0.0, 0.0, 0.0));
  gate.set_paused(true);
  for (int i = 1; i <= 5; ++i) {
    const GateDecision d = gate.decide(input(0.01 * i, 0.0, 0.0));
    EXPECT_TRUE(d.keep);
    EXPECT_EQ(d.reason, GateReason::kPaused);
  }
  gate.set_paused(false);
  EXPECT_FALSE(gate.decide(input(0.06, 0.0, 0.0)).keep);
}

TEST(FrameGate, ResetAndClockJumpBackwardsKeepNextFrameAsFirst) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(5.0, 0.0, 0.0));
  gate.reset();
  EXPECT_EQ(gate.decide(input(5.1, 0.0, 0.0)).reason, GateReason::kFirstFrame);
  const GateDecision back = gate.decide(input(1.0, 0.0, 0.0));
  EXPECT_TRUE(back.keep);
  EXPECT_EQ(back.reason, GateReason::kFirstFrame);
  EXPECT_FALSE(gate.decide(input(1.1, 0.0, 0.0)).keep);
}

TEST(FrameGate, NaNDivergenceNeverTriggersKeepButGapStillDoes) {
  FrameGate gate(simple_options());
  (void)gate.decide(input(0.0, 0.0, 0.0));
  EXPECT_FALSE(gate.decide(input(0.1, kNaN, kNaN)).keep);
  EXPECT_EQ(gate.decide(input(0.2, kNaN, 0.9)).reason, GateReason::kDepth);
  EXPECT_EQ(gate.decide(input(1.5, kNaN, kNaN)).reason, GateReason::kGap);
}

TEST(FrameGate, ValidateNamesEveryBrokenOption) {
  GateOptions o;
  o.kappa = 1.5;
  o.max_gap_s = 0.0;
  o.tau_min_depth = 0.3;
  o.tau_max_depth = 0.1;
  o.law = ThresholdLaw::kCustom;
  std::string problems;
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    problems = e.what();
  }
  EXPECT_NE(problems.find("kappa"), std::string::npos);
  EXPECT_NE(problems.find("max_gap_s"), std::string::npos);
  EXPECT_NE(problems.find("tau_min_depth"), std::string::npos);
  EXPECT_NE(problems.find("custom_law"), std::string::npos);
  EXPECT_THROW(FrameGate{o}, std::invalid_argument);
  EXPECT_NO_THROW(GateOptions{}.validate());
}

TEST(FrameGate, ReasonNamesAreStable) {
  EXPECT_STREQ(to_string(GateReason::kFirstFrame), "first_frame");
  EXPECT_STREQ(to_string(GateReason::kBelowThreshold), "below_threshold");
  EXPECT_STREQ(to_string(GateReason::kGap), "gap");
}

TEST(FrameGate, DecideDoesNotAllocate) {
  FrameGate gate(GateOptions{});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 0.3);
  (void)gate.decide(input(0.0, 0.0, 0.0));
  // The counter sees allocations (a volatile pointer keeps the compiler from eliding this pair).
  static std::vector<int>* volatile probe = nullptr;
  const long probe_before = g_allocations.load();
  probe = new std::vector<int>(16);
  delete probe;
  ASSERT_GE(g_allocations.load() - probe_before, 2);
  const long before = g_allocations.load();
  int kept = 0;
  for (int i = 1; i < 10000; ++i) {
    kept += gate.decide(input(0.01 * i, unit(rng), unit(rng), 1.0 - i * 1e-4, 0.3, {0.5, 0.5})).keep;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(kept, 0);
}

}  // namespace
}  // namespace slamadapt::policies
