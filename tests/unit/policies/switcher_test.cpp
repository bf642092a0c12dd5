// Profile switcher: climbing, coming down after a dwell, anti-thrashing, out of envelope, commands,
// switch costs, and (with the frame gate) that a switch never loses a frame.
#include "alloc_counter.hpp"  // first: replaces operator new/delete for this program

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "slamadapt/policies/frame_gate.hpp"
#include "slamadapt/policies/profile_switcher.hpp"

using slamadapt::test::g_allocations;

namespace slamadapt::policies {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ProfilePoint point(const char* name, double bound, double time_ms, double ate_m) {
  ProfilePoint p;
  p.name = name;
  p.ms_bound = {bound, bound};
  p.metrics.ate_m = ate_m;
  p.metrics.time_per_frame_ms = time_ms;
  return p;
}

// fast < mid < robust in cost and bound; "slow" covers the most but is over a 50 ms budget.
std::vector<ProfilePoint> front() {
  return {point("robust", 1.0, 40.0, 0.03), point("fast", 0.2, 10.0, 0.05),
          point("mid", 0.5, 20.0, 0.04), point("slow", 2.0, 100.0, 0.02)};
}
constexpr std::size_t kRobust = 0;
constexpr std::size_t kFast = 1;
constexpr std::size_t kMid = 2;
constexpr std::size_t kSlow = 3;

ApplicationTargets budget_50ms() {
  ApplicationTargets t;
  t.frame_budget_ms = 50.0;
  return t;
}

SwitcherOptions raw_options() {
  SwitcherOptions o;
  o.statistic = DivergenceStatistic::kRaw;
  o.down_margin = 0.5;
  o.down_dwell_s = 2.0;
  o.min_dwell_s = 1.0;
  return o;
}

Divergence both(double d) { return {d, d}; }

TEST(ProfileSwitcher, StartsOnCheapestEligibleProfile) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  EXPECT_EQ(s.active(), kFast);
  EXPECT_TRUE(s.eligible(kRobust));
  EXPECT_FALSE(s.eligible(kSlow));
}

TEST(ProfileSwitcher, ClimbsToCheapestProfileCoveringTheDivergence) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  EXPECT_FALSE(s.update(0.0, both(0.1)).switched);
  const SwitchDecision d = s.update(0.1, {0.3, 0.1});
  ASSERT_TRUE(d.switched);
  EXPECT_EQ(d.active, kMid);  // covers 0.3; robust would too but costs more
  ASSERT_EQ(d.event_count, 1);
  const SwitchEvent& e = d.events[0];
  EXPECT_EQ(e.reason, SwitchReason::kBoundExceeded);
  EXPECT_EQ(e.from, kFast);
  EXPECT_EQ(e.to, kMid);
  EXPECT_DOUBLE_EQ(e.statistic.intensity, 0.3);
  EXPECT_DOUBLE_EQ(e.from_bound.intensity, 0.2);
  EXPECT_DOUBLE_EQ(e.to_bound.intensity, 0.5);
  EXPECT_DOUBLE_EQ(e.t_s, 0.1);
}

TEST(ProfileSwitcher, EitherComponentOutsideTheBoundClimbs) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  EXPECT_EQ(s.update(0.0, {0.0, 0.7}).active, kRobust);
}

TEST(ProfileSwitcher, WindowQuantileIgnoresSingleSpikeButNotTwo) {
  SwitcherOptions o = raw_options();
  o.statistic = DivergenceStatistic::kWindowQuantile;  // defaults: 5 frames, q 0.75
  ProfileSwitcher s(front(), budget_50ms(), o);
  double t = 0.0;
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(s.update(t += 0.1, both(0.05)).switched);
  EXPECT_FALSE(s.update(t += 0.1, both(0.9)).switched);  // one exposure spike
  EXPECT_FALSE(s.update(t += 0.1, both(0.05)).switched);
  const SwitchDecision d = s.update(t += 0.1, both(0.45));  // second high frame within 5
  EXPECT_TRUE(d.switched);
  EXPECT_EQ(d.active, kMid);  // s = 2nd largest of {0.05, 0.9, 0.05, 0.45, 0.05} = 0.45
  EXPECT_DOUBLE_EQ(d.statistic.intensity, 0.45);
}

TEST(ProfileSwitcher, RawStatisticReactsToSingleSpike) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  EXPECT_TRUE(s.update(0.0, both(0.9)).switched);
}

TEST(ProfileSwitcher, ComesDownAfterDwellWellInsideCheaperBound) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  ASSERT_EQ(s.update(0.0, both(0.8)).active, kRobust);
  // 0.05 is well inside fast (0.5 * 0.2 = 0.1): calm from t = 1.0, dwell 2 s -> down at t = 3.0.
  double t = 1.0;
  for (; t < 2.95; t += 0.1) {
    ASSERT_FALSE(s.update(t, both(0.05)).switched) << "t = " << t;
  }
  const SwitchDecision d = s.update(3.0, both(0.05));
  ASSERT_TRUE(d.switched);
  EXPECT_EQ(d.active, kFast);  // the cheapest calm profile, skipping mid
  EXPECT_EQ(d.events[0].reason, SwitchReason::kCalm);
  EXPECT_NEAR(d.events[0].calm_s, 2.0, 1e-9);
  EXPECT_NEAR(d.events[0].time_in_from_s, 3.0, 1e-9);
}

TEST(ProfileSwitcher, StaysUpWhileOnlyJustInsideCheaperBound) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  ASSERT_EQ(s.update(0.0, both(0.8)).active, kRobust);
  // 0.15 is inside fast's bound (0.2) but not well inside it (0.1); it is well inside mid (0.25).
  double t = 0.0;
  std::size_t active = kRobust;
  for (int i = 0; i < 100; ++i) active = s.update(t += 0.1, both(0.15)).active;
  EXPECT_EQ(active, kMid);
}

TEST(ProfileSwitcher, CalmDwellRestartsWhenDivergenceRises) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  ASSERT_EQ(s.update(0.0, both(0.8)).active, kRobust);
  ASSERT_FALSE(s.update(1.0, both(0.05)).switched);
  ASSERT_FALSE(s.update(2.5, both(0.3)).switched);  // inside robust, not well inside fast or mid
  ASSERT_FALSE(s.update(3.0, both(0.05)).switched);  // calm again from 3.0
  EXPECT_FALSE(s.update(4.9, both(0.05)).switched);
  EXPECT_TRUE(s.update(5.0, both(0.05)).switched);
}

TEST(ProfileSwitcher, NeverSwitchesTwiceWithinMinDwell) {
  SwitcherOptions o = raw_options();
  o.down_dwell_s = 0.0;  // as eager as possible: only min_dwell_s holds it back
  o.min_dwell_s = 0.5;
  ProfileSwitcher s(front(), budget_50ms(), o);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> d(0.0, 1.2);
  double last_switch = -1e9;
  int switches = 0;
  int held = 0;
  for (int i = 0; i < 5000; ++i) {
    const double t = 0.033 * i;
    const SwitchDecision r = s.update(t, {d(rng), d(rng)});
    held += r.held_by_dwell ? 1 : 0;
    if (r.switched) {
      EXPECT_GE(t - last_switch, o.min_dwell_s - 1e-12) << "at t = " << t;
      last_switch = t;
      ++switches;
    }
  }
  EXPECT_GT(switches, 10);
  EXPECT_GT(held, 0);
  EXPECT_EQ(s.switch_count(), switches);
}

TEST(ProfileSwitcher, HeldClimbHappensOnceMinDwellHasPassed) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  ASSERT_EQ(s.update(0.0, both(0.3)).active, kMid);
  const SwitchDecision held = s.update(0.5, both(0.8));
  EXPECT_FALSE(held.switched);
  EXPECT_TRUE(held.held_by_dwell);
  EXPECT_EQ(held.active, kMid);
  EXPECT_EQ(s.update(1.0, both(0.8)).active, kRobust);
}

TEST(ProfileSwitcher, OutOfEnvelopeTakesMostRobustEligibleAndReportsIt) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  const SwitchDecision d = s.update(0.0, both(1.5));
  EXPECT_TRUE(d.out_of_envelope);
  EXPECT_EQ(d.active, kRobust);  // "slow" covers 1.5 but is over the frame budget
  ASSERT_EQ(d.event_count, 1);
  EXPECT_EQ(d.events[0].reason, SwitchReason::kOutOfEnvelope);
  EXPECT_TRUE(d.events[0].switched);
  // Still out: no new event.
  const SwitchDecision again = s.update(1.5, both(1.7));
  EXPECT_TRUE(again.out_of_envelope);
  EXPECT_EQ(again.event_count, 0);
  // Back in: a status event, no switch by itself (robust covers 0.6).
  const SwitchDecision back = s.update(2.0, both(0.6));
  EXPECT_FALSE(back.out_of_envelope);
  ASSERT_EQ(back.event_count, 1);
  EXPECT_EQ(back.events[0].reason, SwitchReason::kBackInEnvelope);
  EXPECT_FALSE(back.events[0].switched);
}

TEST(ProfileSwitcher, OutOfEnvelopeWhileAlreadyOnMostRobustIsStillReported) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options(), kRobust);
  const SwitchDecision d = s.update(0.0, both(3.0));
  EXPECT_TRUE(d.out_of_envelope);
  EXPECT_FALSE(d.switched);
  ASSERT_EQ(d.event_count, 1);
  EXPECT_EQ(d.events[0].reason, SwitchReason::kOutOfEnvelope);
}

TEST(ProfileSwitcher, ForcedProfileIsHonouredUntilReleased) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  const SwitchEvent e = s.force(kSlow, 0.0);  // ineligible, but an operator asked for it
  EXPECT_TRUE(e.switched);
  EXPECT_EQ(e.reason, SwitchReason::kForced);
  EXPECT_EQ(s.active(), kSlow);
  double t = 0.0;
  for (int i = 0; i < 200; ++i) {
    const SwitchDecision d = s.update(t += 0.1, both(i % 2 == 0 ? 0.01 : 3.0));
    ASSERT_FALSE(d.switched);
    ASSERT_TRUE(d.forced);
  }
  // Released on an ineligible profile: back to an eligible one at once.
  const auto released = s.release(t);
  ASSERT_TRUE(released.has_value());
  EXPECT_TRUE(released->switched);
  EXPECT_EQ(released->reason, SwitchReason::kReleased);
  EXPECT_TRUE(s.eligible(s.active()));
  EXPECT_FALSE(s.forced());
  EXPECT_FALSE(s.release(t).has_value());
  EXPECT_THROW(s.force(17, t), std::out_of_range);
}

TEST(ProfileSwitcher, TargetChangeMovesOffAnIneligibleProfile) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  ASSERT_EQ(s.active(), kFast);
  ApplicationTargets strict = budget_50ms();
  strict.max_ate_m = 0.035;  // only robust (0.03) meets it within the budget
  const std::vector<SwitchEvent> events = s.set_targets(strict, 5.0);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].reason, SwitchReason::kTargetsChanged);
  EXPECT_EQ(s.active(), kRobust);
  // Nothing cheaper is eligible now: it stays however calm the scene is.
  double t = 5.0;
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(s.update(t += 0.1, both(0.0)).switched);
}

TEST(ProfileSwitcher, NoEligibleProfileIsReportedAndAllProfilesServe) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  ApplicationTargets impossible;
  impossible.max_ate_m = 0.001;
  const std::vector<SwitchEvent> events = s.set_targets(impossible, 1.0);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].reason, SwitchReason::kNoEligibleProfile);
  EXPECT_EQ(s.update(2.0, both(1.5)).active, kSlow);  // every profile eligible again
}

TEST(ProfileSwitcher, SwitchCostComesFromTheGivenPairs) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  std::vector<SwitchCost> costs(16, SwitchCost::kLive);
  costs[kFast * 4 + kMid] = SwitchCost::kReinit;
  s.set_switch_costs(costs);
  const SwitchDecision d = s.update(0.0, both(0.3));
  ASSERT_TRUE(d.switched);
  EXPECT_EQ(d.cost, SwitchCost::kReinit);
  EXPECT_EQ(d.events[0].cost, SwitchCost::kReinit);
  EXPECT_EQ(s.switch_cost(kMid, kFast), SwitchCost::kLive);
  EXPECT_THROW(s.set_switch_costs(std::vector<SwitchCost>(3)), std::invalid_argument);
}

TEST(ProfileSwitcher, SwitchDownThatCostsAReinitWaitsLonger) {
  SwitcherOptions o = raw_options();
  o.down_dwell_s = 2.0;
  o.down_dwell_reinit_s = 6.0;
  ProfileSwitcher s(front(), budget_50ms(), o);
  std::vector<SwitchCost> costs(16, SwitchCost::kLive);
  costs[kRobust * 4 + kFast] = SwitchCost::kReinit;  // robust -> fast loses the map
  s.set_switch_costs(costs);
  ASSERT_EQ(s.update(0.0, both(0.8)).active, kRobust);
  // Calm for fast (reinit, 6 s) and for mid (live, 2 s) from t = 1: mid comes first.
  SwitchDecision d;
  double t = 1.0;
  for (; t < 3.0 - 1e-9; t += 0.1) ASSERT_FALSE(s.update(t, both(0.05)).switched);
  d = s.update(3.0, both(0.05));
  ASSERT_TRUE(d.switched);
  EXPECT_EQ(d.active, kMid);
  EXPECT_EQ(d.cost, SwitchCost::kLive);
  // Up again and calm: with only the reinit path cheaper than robust, it waits the longer dwell.
  ProfileSwitcher r(front(), budget_50ms(), o, kRobust);
  std::vector<SwitchCost> costs2(16, SwitchCost::kReinit);
  r.set_switch_costs(costs2);
  for (t = 0.0; t < 6.0 - 1e-9; t += 0.1) ASSERT_FALSE(r.update(t, both(0.05)).switched) << t;
  d = r.update(6.0, both(0.05));
  ASSERT_TRUE(d.switched);
  EXPECT_EQ(d.active, kFast);
  EXPECT_EQ(d.cost, SwitchCost::kReinit);
}

TEST(ProfileSwitcher, EnergyCostMetricOrdersByEnergyPerFrame) {
  std::vector<ProfilePoint> p = {point("a", 0.5, 10.0, 0.05), point("b", 0.5, 20.0, 0.05)};
  p[0].metrics.energy_j_per_frame = 0.9;
  p[1].metrics.energy_j_per_frame = 0.2;
  SwitcherOptions o = raw_options();
  EXPECT_EQ(ProfileSwitcher(p, {}, o).active(), 0u);
  o.cost = CostMetric::kEnergyPerFrame;
  EXPECT_EQ(ProfileSwitcher(p, {}, o).active(), 1u);
}

TEST(ProfileSwitcher, RejectsBadSetUpWithEveryProblemNamed) {
  std::vector<ProfilePoint> p = front();
  p[1].ms_bound.depth = -1.0;
  p[2].metrics.time_per_frame_ms = kNaN;
  SwitcherOptions o;
  o.window_frames = 0;
  try {
    ProfileSwitcher s(p, {}, o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'fast': ms_bound.depth"), std::string::npos) << what;
    EXPECT_NE(what.find("'mid': metrics.time_per_frame_ms"), std::string::npos) << what;
    EXPECT_NE(what.find("window_frames"), std::string::npos) << what;
  }
  EXPECT_THROW(ProfileSwitcher({}, {}, {}), std::invalid_argument);
  EXPECT_THROW(ProfileSwitcher(front(), {}, {}, 9), std::invalid_argument);
}

TEST(ProfileSwitcher, NaNComponentIsLeftOutOfTheStatistic) {
  ProfileSwitcher s(front(), budget_50ms(), SwitcherOptions{});
  const SwitchDecision d = s.update(0.0, {0.1, kNaN});
  EXPECT_DOUBLE_EQ(d.statistic.intensity, 0.1);
  EXPECT_TRUE(std::isnan(d.statistic.depth));
  EXPECT_FALSE(d.switched);
}

TEST(ProfileSwitcher, FindsProfilesByName) {
  ProfileSwitcher s(front(), budget_50ms(), raw_options());
  EXPECT_EQ(s.find("mid"), kMid);
  EXPECT_FALSE(s.find("nope").has_value());
}

TEST(ProfileSwitcher, AlternatingSlowAndFastPhasesSwitchWithoutThrashing) {
  // 12 phases of 6 s at 30 Hz: slow motion (divergence ~0.04, well inside fast) and fast motion
  // (~0.35, needs mid), both with isolated single-frame exposure spikes of 0.9 (one every 37
  // frames: with the last kept frame as reference an exposure step is one high frame).
  ProfileSwitcher s(front(), budget_50ms(), SwitcherOptions{});
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  const int phases = 12;
  int switches = 0;
  int fast_frames_on_mid = 0;
  int fast_frames = 0;
  for (int f = 0; f < phases * 180; ++f) {
    const bool fast_phase = (f / 180) % 2 == 1;
    double d = (fast_phase ? 0.35 : 0.04) + noise(rng);
    if (f % 37 == 0) d = 0.9;
    const SwitchDecision r = s.update(f / 30.0, both(std::max(0.0, d)));
    switches += r.switched ? 1 : 0;
    if (fast_phase && f % 180 >= 30) {  // a second into the phase
      ++fast_frames;
      fast_frames_on_mid += r.active == kMid ? 1 : 0;
    }
  }
  EXPECT_LE(switches, (phases - 1) + 2);
  EXPECT_GE(switches, phases - 1);
  EXPECT_GT(fast_frames_on_mid, fast_frames * 9 / 10);
}

TEST(ProfileSwitcher, SwitchNeverLosesAFrame) {
  // Gate and switcher as the runtime chains them, on seeded streams: every kept frame reaches the
  // switcher; a switch happens only on a kept frame and changes the bound the gate caps with from
  // the next frame on; and frames keep reaching SLAM across switches (no gap beyond max_gap_s plus
  // one frame period), however often the profile changes.
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    GateOptions go;
    go.max_gap_s = 0.3;
    FrameGate gate(go);
    SwitcherOptions so;
    so.min_dwell_s = 0.2;
    so.down_dwell_s = 0.5;
    ProfileSwitcher switcher(front(), budget_50ms(), so);
    const double period = 1.0 / 30.0;
    double last_kept = 0.0;
    int kept = 0;
    int fed = 0;
    for (int f = 0; f < 900; ++f) {
      const double t = f * period;
      const double level = (f / 60) % 3 == 0 ? 0.5 : 0.03;
      const Divergence d{level * unit(rng) * 2.0, level * unit(rng) * 2.0};
      const std::size_t active_before = switcher.active();
      GateInput in;
      in.t_s = t;
      in.divergence = d;
      in.state_of_charge = 1.0 - t / 60.0;
      in.active_bound = switcher.profile(active_before).ms_bound;
      const GateDecision g = gate.decide(in);
      ASSERT_LE(g.thresholds.intensity, go.kappa * in.active_bound.intensity + 1e-15);
      if (!g.keep) continue;
      ++kept;
      if (f > 0) {
        ASSERT_LE(t - last_kept, go.max_gap_s + period + 1e-9);
      }
      last_kept = t;
      const SwitchDecision r = switcher.update(t, d);
      ++fed;
      if (r.switched) {
        ASSERT_NE(r.active, active_before);
        ASSERT_EQ(switcher.active(), r.active);
      }
    }
    EXPECT_EQ(kept, fed);
    EXPECT_GT(switcher.switch_count(), 0) << "seed " << seed;
  }
}

TEST(ProfileSwitcher, UpdateDoesNotAllocate) {
  ProfileSwitcher s(front(), budget_50ms(), SwitcherOptions{});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(0.0, 1.5);
  (void)s.update(0.0, both(0.1));
  static std::vector<int>* volatile probe = nullptr;
  const long probe_before = g_allocations.load();
  probe = new std::vector<int>(16);
  delete probe;
  ASSERT_GE(g_allocations.load() - probe_before, 2);
  const long before = g_allocations.load();
  long switches = 0;
  for (int i = 1; i < 20000; ++i) switches += s.update(0.01 * i, {d(rng), d(rng)}).switched ? 1 : 0;
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(switches, 0);
}

TEST(ProfileSwitcher, ReasonAndCostNamesAreStable) {
  EXPECT_STREQ(to_string(SwitchReason::kBoundExceeded), "bound_exceeded");
  EXPECT_STREQ(to_string(SwitchReason::kOutOfEnvelope), "out_of_envelope");
  EXPECT_STREQ(to_string(SwitchCost::kReinit), "reinit");
}

}  // namespace
}  // namespace slamadapt::policies
