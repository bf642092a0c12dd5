// Tracking guard: holds after lost / low inliers / high residual, the early warning on a fast fall,
// recovery, the duty limit, "not measured" quality, the loop with KeepBudget, and no allocation.
#include "slamadapt/policies/tracking_guard.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"  // first: replaces operator new/delete for this program
#include "slamadapt/policies/keep_budget.hpp"

using slamadapt::test::g_allocations;

namespace slamadapt::policies {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TrackingQuality good(double inliers = 0.8) { return {inliers, 0.01, false}; }
TrackingQuality lost() { return {kNaN, kNaN, true}; }

bool is_normal(const GuardAdvice& a) {
  return !a.force_keep && a.tau_scale == 1.0 && a.reason == GuardReason::kNone;
}

/// Feeds `n` good reports, one advice per report (one processed frame per received frame).
void settle(TrackingGuard& guard, int n, double inliers = 0.8) {
  for (int i = 0; i < n; ++i) {
    guard.report(good(inliers));
    ASSERT_TRUE(is_normal(guard.advise()));
  }
}

TEST(TrackingGuard, IsANoOpWhenThePipelineReportsNoQuality) {
  TrackingGuardOptions o;
  o.max_residual_m = 0.05;
  TrackingGuard guard(o);
  for (int i = 0; i < 1000; ++i) {
    if (i % 2 == 0) guard.report(TrackingQuality{});  // all NaN, not lost
    EXPECT_TRUE(is_normal(guard.advise())) << i;
  }
  EXPECT_TRUE(std::isnan(guard.inlier_mean()));
  EXPECT_EQ(guard.forced_frames() + guard.scaled_frames() + guard.backoff_frames(), 0);
  // A pipeline that never reports: the same.
  TrackingGuard silent(o);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(is_normal(silent.advise()));
}

TEST(TrackingGuard, KeepsTheNextKFramesAfterALostReport) {
  TrackingGuardOptions o;
  o.hold_frames = 5;
  TrackingGuard guard(o);
  settle(guard, 10);
  guard.report(lost());
  for (int i = 0; i < 5; ++i) {
    const GuardAdvice a = guard.advise();
    EXPECT_TRUE(a.force_keep) << i;
    EXPECT_EQ(a.reason, GuardReason::kLost);
    EXPECT_EQ(a.tau_scale, 1.0);
  }
  EXPECT_TRUE(is_normal(guard.advise()));
  EXPECT_EQ(guard.forced_frames(), 5);
}

TEST(TrackingGuard, KeepsFramesAfterLowInliersOrAHighResidual) {
  TrackingGuardOptions o;
  o.min_inlier_fraction = 0.3;
  o.max_residual_m = 0.05;
  o.hold_frames = 3;
  o.inlier_drop_fraction = 1.0;  // off: 0.25 is also a fall from 0.8, tested on its own below
  TrackingGuard guard(o);
  settle(guard, 10);
  guard.report({0.25, 0.01, false});
  for (int i = 0; i < 3; ++i) EXPECT_EQ(guard.advise().reason, GuardReason::kLowInliers);
  EXPECT_TRUE(is_normal(guard.advise()));
  guard.report({0.8, 0.08, false});
  for (int i = 0; i < 3; ++i) {
    const GuardAdvice a = guard.advise();
    EXPECT_TRUE(a.force_keep);
    EXPECT_EQ(a.reason, GuardReason::kHighResidual);
  }
  EXPECT_TRUE(is_normal(guard.advise()));
  // A residual alone (inliers not measured) is enough; so is an infinite residual.
  guard.report({kNaN, kInf, false});
  EXPECT_EQ(guard.advise().reason, GuardReason::kHighResidual);
}

TEST(TrackingGuard, ResidualRuleIsOffByDefault) {
  TrackingGuard guard(TrackingGuardOptions{});
  settle(guard, 10);
  guard.report({0.8, 10.0, false});
  EXPECT_TRUE(is_normal(guard.advise()));
}

TEST(TrackingGuard, LowersTauAfterAFastFallOfTheInlierFraction) {
  TrackingGuardOptions o;  // drop 0.3, soft hold 10 frames at 0.5
  TrackingGuard guard(o);
  settle(guard, 20, 0.8);
  guard.report(good(0.5));  // 0.5 < 0.7 * 0.8 = 0.56, above min_inlier_fraction 0.3
  for (int i = 0; i < 10; ++i) {
    const GuardAdvice a = guard.advise();
    EXPECT_FALSE(a.force_keep);
    EXPECT_DOUBLE_EQ(a.tau_scale, 0.5);
    EXPECT_EQ(a.reason, GuardReason::kInlierDrop);
  }
  EXPECT_TRUE(is_normal(guard.advise()));
  EXPECT_EQ(guard.scaled_frames(), 10);
}

TEST(TrackingGuard, ASlowDeclineIsNoWarning) {
  TrackingGuard guard(TrackingGuardOptions{});
  double f = 0.9;
  for (int i = 0; i < 200; ++i) {
    f -= 0.002;  // 0.9 -> 0.5 over 200 reports: the mean follows
    guard.report(good(f));
    EXPECT_TRUE(is_normal(guard.advise())) << i;
  }
}

TEST(TrackingGuard, ALastingNewLevelBecomesTheMean) {
  TrackingGuard guard(TrackingGuardOptions{});
  settle(guard, 20, 0.8);
  int warned = 0;
  std::vector<int> scaled;
  for (int i = 0; i < 60; ++i) {
    guard.report(good(0.5));
    scaled.push_back(guard.advise().tau_scale < 1.0);
    warned += scaled.back();
  }
  // Warned while the mean still remembers 0.8, then quiet: 0.5 is the new normal.
  EXPECT_GT(warned, 0);
  for (int i = 40; i < 60; ++i) EXPECT_EQ(scaled[std::size_t(i)], 0) << i;
  EXPECT_NEAR(guard.inlier_mean(), 0.5, 0.01);
}

TEST(TrackingGuard, EarlyWarningWaitsForEnoughReports) {
  TrackingGuardOptions o;
  o.min_reports_for_drop = 5;
  TrackingGuard guard(o);
  settle(guard, 3, 0.8);
  guard.report(good(0.4));  // would be a fall, but only 3 reports make the mean
  EXPECT_TRUE(is_normal(guard.advise()));
}

TEST(TrackingGuard, RecoveryReturnsToNormalKFramesAfterTheLastBadReport) {
  TrackingGuardOptions o;
  o.hold_frames = 4;
  TrackingGuard guard(o);
  settle(guard, 10);
  guard.report(lost());
  EXPECT_TRUE(guard.advise().force_keep);
  guard.report(lost());  // re-arms: 4 from here, not 3 + 4
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(guard.advise().force_keep) << i;
  EXPECT_TRUE(is_normal(guard.advise()));
  // A good report does not cut a hold short (one lucky frame is no recovery).
  guard.report(lost());
  EXPECT_TRUE(guard.advise().force_keep);
  guard.report(good());
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(guard.advise().force_keep) << i;
  EXPECT_TRUE(is_normal(guard.advise()));
}

TEST(TrackingGuard, ForceWinsOverTheScaleAndTheScaleResumesAfter) {
  TrackingGuardOptions o;
  o.hold_frames = 2;
  o.soft_hold_frames = 5;
  TrackingGuard guard(o);
  settle(guard, 20, 0.8);
  guard.report(good(0.5));  // soft: 5 frames
  guard.report(lost());     // hard: 2 frames
  GuardAdvice a = guard.advise();
  EXPECT_TRUE(a.force_keep);
  EXPECT_EQ(a.reason, GuardReason::kLost);
  EXPECT_TRUE(guard.advise().force_keep);
  for (int i = 0; i < 3; ++i) {
    a = guard.advise();
    EXPECT_FALSE(a.force_keep);
    EXPECT_EQ(a.reason, GuardReason::kInlierDrop);
  }
  EXPECT_TRUE(is_normal(guard.advise()));
}

TEST(TrackingGuard, LostFramesDoNotMoveTheMean) {
  TrackingGuard guard(TrackingGuardOptions{});
  settle(guard, 20, 0.8);
  guard.report({0.05, kNaN, true});  // a failed ICP's ratio says nothing about healthy tracking
  EXPECT_DOUBLE_EQ(guard.inlier_mean(), 0.8);
}

TEST(TrackingGuard, OutOfRangeValuesAreNotMeasured) {
  TrackingGuardOptions o;
  o.max_residual_m = 0.05;
  TrackingGuard guard(o);
  settle(guard, 20, 0.8);
  for (const TrackingQuality q : {TrackingQuality{1.5, kNaN, false},
                                  TrackingQuality{-0.1, kNaN, false},
                                  TrackingQuality{kNaN, -1.0, false},
                                  TrackingQuality{kInf, kNaN, false},
                                  TrackingQuality{-kInf, kNaN, false}}) {
    guard.report(q);
    EXPECT_TRUE(is_normal(guard.advise()));
  }
  EXPECT_DOUBLE_EQ(guard.inlier_mean(), 0.8);
}

TEST(TrackingGuard, BacksOffAfterTheDutyLimit) {
  TrackingGuardOptions o;
  o.max_hold_frames = 60;
  o.backoff_frames = 30;
  TrackingGuard guard(o);
  int forced = 0, backoff = 0;
  std::vector<GuardReason> reasons;
  for (int i = 0; i < 900; ++i) {
    guard.report(lost());  // a pipeline that never recovers
    const GuardAdvice a = guard.advise();
    forced += a.force_keep;
    backoff += a.reason == GuardReason::kBackoff;
    reasons.push_back(a.reason);
  }
  EXPECT_EQ(forced, 600);  // 10 cycles of 60 forced + 30 silent
  EXPECT_EQ(backoff, 300);
  for (int i = 60; i < 90; ++i) EXPECT_EQ(reasons[std::size_t(i)], GuardReason::kBackoff);
  EXPECT_EQ(reasons[90], GuardReason::kLost);
  // No limit: every frame forced.
  o.max_hold_frames = 0;
  TrackingGuard unlimited(o);
  for (int i = 0; i < 300; ++i) {
    unlimited.report(lost());
    EXPECT_TRUE(unlimited.advise().force_keep);
  }
}

TEST(TrackingGuard, ResetForgetsHoldsAndTheMean) {
  TrackingGuard guard(TrackingGuardOptions{});
  settle(guard, 20, 0.8);
  guard.report(lost());
  guard.reset();
  EXPECT_TRUE(is_normal(guard.advise()));
  EXPECT_TRUE(std::isnan(guard.inlier_mean()));
  EXPECT_EQ(guard.reports(), 0);
}

TEST(TrackingGuard, ValidateNamesEveryBrokenField) {
  TrackingGuardOptions o;
  o.min_inlier_fraction = 1.5;
  o.max_residual_m = 0.0;
  o.inlier_drop_fraction = 0.0;
  o.mean_reports = 0.5;
  o.min_reports_for_drop = 0;
  o.hold_frames = 0;
  o.soft_hold_frames = 0;
  o.soft_tau_scale = 1.5;
  o.max_hold_frames = 10;
  o.backoff_frames = 0;
  try {
    TrackingGuard guard(o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* field : {"min_inlier_fraction",
                              "max_residual_m",
                              "inlier_drop_fraction",
                              "mean_reports",
                              "min_reports_for_drop",
                              "hold_frames",
                              "soft_hold_frames",
                              "soft_tau_scale",
                              "backoff_frames"}) {
      EXPECT_NE(what.find(std::string("TrackingGuardOptions.") + field), std::string::npos)
          << field << " in:\n"
          << what;
    }
  }
  o = TrackingGuardOptions{};
  o.max_hold_frames = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.max_residual_m = kNaN;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_NO_THROW(TrackingGuardOptions{}.validate());
}

TEST(TrackingGuard, ReasonNamesAreStable) {
  EXPECT_STREQ(to_string(GuardReason::kNone), "none");
  EXPECT_STREQ(to_string(GuardReason::kLost), "lost");
  EXPECT_STREQ(to_string(GuardReason::kLowInliers), "low_inliers");
  EXPECT_STREQ(to_string(GuardReason::kHighResidual), "high_residual");
  EXPECT_STREQ(to_string(GuardReason::kInlierDrop), "inlier_drop");
  EXPECT_STREQ(to_string(GuardReason::kBackoff), "backoff");
}

// The loop as the gate would close it: advice into BudgetInput. Guarded frames are kept (or judged
// against a lower tau) and do not move the budget's tau; after the hold the budget resumes where it
// was.
TEST(TrackingGuard, DrivesTheKeepBudgetWithoutChargingIt) {
  KeepBudgetOptions bo;
  bo.keep_fraction = 0.25;
  bo.charge_forced = false;  // the mode this test is about (the default charges them)
  KeepBudget budget(bo);
  TrackingGuard guard(TrackingGuardOptions{});
  std::mt19937 rng(21);
  std::lognormal_distribution<double> motion(0.0, 0.5);
  double accumulated = 0.0;
  int kept_in_hold = 0;
  double tau_before_hold = kNaN;
  for (int i = 0; i < 2000; ++i) {
    if (i == 1000) {
      guard.report(lost());
      tau_before_hold = budget.tau();
    }
    accumulated += motion(rng);
    const GuardAdvice a = guard.advise();
    BudgetInput in;
    in.measure = accumulated;
    in.force_keep = a.force_keep;
    in.tau_scale = a.tau_scale;
    const BudgetDecision d = budget.decide(in);
    if (d.keep) accumulated = 0.0;
    if (a.force_keep) {
      EXPECT_TRUE(d.keep);
      EXPECT_FALSE(d.charged);
      ++kept_in_hold;
    }
    if (i == 1004) {
      EXPECT_EQ(budget.tau(), tau_before_hold);
    }
  }
  EXPECT_EQ(kept_in_hold, 5);
}

TEST(TrackingGuard, ReportAndAdviseDoNotAllocate) {
  TrackingGuardOptions o;
  o.max_residual_m = 0.05;
  TrackingGuard guard(o);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  static std::vector<int>* volatile probe = nullptr;
  const long probe_before = g_allocations.load();
  probe = new std::vector<int>(16);
  delete probe;
  ASSERT_GE(g_allocations.load() - probe_before, 2);
  const long before = g_allocations.load();
  int guarded = 0;
  for (int i = 0; i < 20000; ++i) {
    TrackingQuality q;
    q.inlier_fraction = (i % 13 == 0) ? kNaN : unit(rng);
    q.residual_m = (i % 7 == 0) ? kNaN : 0.1 * unit(rng);
    q.lost = i % 101 == 0;
    guard.report(q);
    guarded += !is_normal(guard.advise());
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(guarded, 0);
}

}  // namespace
}  // namespace slamadapt::policies
