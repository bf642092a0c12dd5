// Keep budget: convergence to the keep fraction on random streams, steadiness, bursts, scale
// changes, the max gap, unmeasured frames, battery and backlog, bad input, and no allocation.
#include "slamadapt/policies/keep_budget.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"  // first: replaces operator new/delete for this program

using slamadapt::test::g_allocations;

namespace slamadapt::policies {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// How the simulated gate measure behaves.
enum class Model {
  kIid,           ///< each frame's measure is a fresh sample (no memory of the gap)
  kAccumulating,  ///< the measure sums per-frame motion since the last kept frame (the gate's case)
};

const char* name_of(Model m) { return m == Model::kIid ? "iid" : "accumulating"; }

/// A stationary random stream of measure values: per-frame motion log-normal (sigma 0.5) times a
/// scale the test may change per frame.
class MeasureStream {
 public:
  MeasureStream(Model model, std::uint32_t seed) : model_(model), rng_(seed) {}

  double next(double scale) {
    const double motion = scale * std::exp(normal_(rng_));
    if (model_ == Model::kIid) return motion;
    accumulated_ += motion;
    return accumulated_;
  }
  void kept() { accumulated_ = 0.0; }

 private:
  Model model_;
  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 0.5};
  double accumulated_ = 0.0;
};

struct Trace {
  std::vector<int> kept;
  std::vector<double> tau;
  std::vector<BudgetReason> reason;

  [[nodiscard]] double fraction(std::size_t from, std::size_t to) const {
    double n = 0.0;
    for (std::size_t i = from; i < to; ++i) n += kept[i];
    return n / static_cast<double>(to - from);
  }
  [[nodiscard]] double log_tau_range(std::size_t from, std::size_t to) const {
    double lo = kInf, hi = -kInf;
    for (std::size_t i = from; i < to; ++i) {
      lo = std::min(lo, std::log(tau[i]));
      hi = std::max(hi, std::log(tau[i]));
    }
    return hi - lo;
  }
};

/// Runs `n` frames through a budget; `scale(i)` multiplies the motion of frame i.
template <typename Scale>
Trace simulate(KeepBudget& budget, MeasureStream& stream, std::size_t n, Scale scale) {
  Trace r;
  for (std::size_t i = 0; i < n; ++i) {
    BudgetInput in;
    in.measure = stream.next(scale(i));
    const BudgetDecision d = budget.decide(in);
    if (d.keep) stream.kept();
    r.kept.push_back(d.keep ? 1 : 0);
    r.tau.push_back(budget.tau());
    r.reason.push_back(d.reason);
  }
  return r;
}

Trace simulate(KeepBudget& budget, MeasureStream& stream, std::size_t n) {
  return simulate(budget, stream, n, [](std::size_t) { return 1.0; });
}

KeepBudgetOptions with_fraction(double f) {
  KeepBudgetOptions o;
  o.keep_fraction = f;
  return o;
}

struct Case {
  Model model;
  double keep_fraction;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return std::string(name_of(info.param.model)) + "_1_over_" +
         std::to_string(static_cast<int>(std::lround(1.0 / info.param.keep_fraction)));
}

class KeepBudgetOnStream : public testing::TestWithParam<Case> {};

// The brief: within +-0.02 of F after a few hundred frames, for F in {1/2, 1/3, 1/4, 1/8}. Measured
// over frames [300, 1300) for five seeds; the cumulative fraction from frame 0 is printed too.
TEST_P(KeepBudgetOnStream, ConvergesToTheKeepFraction) {
  const Case c = GetParam();
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    KeepBudget budget(with_fraction(c.keep_fraction));
    MeasureStream stream(c.model, seed);
    const Trace r = simulate(budget, stream, 1300);
    const double after = r.fraction(300, 1300);
    const double from_start = r.fraction(0, 500);
    std::printf("[ measured ] %s F=%.4f seed=%u kept[300,1300)=%.4f kept[0,500)=%.4f\n",
                name_of(c.model),
                c.keep_fraction,
                seed,
                after,
                from_start);
    EXPECT_NEAR(after, c.keep_fraction, 0.02) << "seed " << seed;
    EXPECT_NEAR(from_start, c.keep_fraction, 0.05) << "seed " << seed;
  }
}

// Steady state: tau wanders within a bounded band (the quantile tracker's own noise) and does not
// grow a limit cycle; measured over frames [1000, 4000).
TEST_P(KeepBudgetOnStream, DoesNotOscillateInSteadyState) {
  const Case c = GetParam();
  KeepBudget budget(with_fraction(c.keep_fraction));
  MeasureStream stream(c.model, 7);
  const Trace r = simulate(budget, stream, 4000);
  const double range = r.log_tau_range(1000, 4000);
  std::printf("[ measured ] %s F=%.4f ln(tau) range over [1000,4000) = %.3f\n",
              name_of(c.model),
              c.keep_fraction,
              range);
  EXPECT_LT(range, 1.2);
  // Over windows of 250 frames the kept fraction stays near F too (no slow swing).
  for (std::size_t from = 1000; from < 4000; from += 250) {
    EXPECT_NEAR(r.fraction(from, from + 250), c.keep_fraction, 0.06) << "window at " << from;
  }
}

// A scale change of the measure by 10x (up or down) at frame 1000 is absorbed: from frame
// 1000 + N the kept fraction is back at F.
TEST_P(KeepBudgetOnStream, AdaptsToAScaleChangeWithinNFrames) {
  constexpr std::size_t kChange = 1000;
  constexpr std::size_t kN = 300;
  const Case c = GetParam();
  for (const double factor : {10.0, 0.1}) {
    KeepBudget budget(with_fraction(c.keep_fraction));
    MeasureStream stream(c.model, 11);
    const Trace r = simulate(budget, stream, kChange + kN + 1000, [&](std::size_t i) {
      return i >= kChange ? factor : 1.0;
    });
    const double after = r.fraction(kChange + kN, kChange + kN + 1000);
    // Frames until tau is within a factor 1.5 of its new level (its geometric mean over the last
    // 500 frames).
    double log_final = 0.0;
    for (std::size_t i = r.tau.size() - 500; i < r.tau.size(); ++i) log_final += std::log(r.tau[i]);
    log_final /= 500.0;
    std::size_t adapted = kChange;
    while (adapted < kChange + kN &&
           std::abs(std::log(r.tau[adapted]) - log_final) > std::log(1.5)) {
      ++adapted;
    }
    std::printf(
        "[ measured ] %s F=%.4f scale x%.1f: tau at its new level after %zu frames; "
        "kept[+%zu,+%zu)=%.4f, "
        "tau ratio %.2f\n",
        name_of(c.model),
        c.keep_fraction,
        factor,
        adapted - kChange,
        kN,
        kN + 1000,
        after,
        r.tau.back() / r.tau[kChange - 1]);
    EXPECT_LT(adapted, kChange + kN) << "factor " << factor;
    EXPECT_NEAR(after, c.keep_fraction, 0.03) << "factor " << factor;
    EXPECT_NEAR(std::log(r.tau.back() / r.tau[kChange - 1]), std::log(factor), 0.7)
        << "factor " << factor;
  }
}

INSTANTIATE_TEST_SUITE_P(Streams,
                         KeepBudgetOnStream,
                         testing::Values(Case{Model::kIid, 1.0 / 2},
                                         Case{Model::kIid, 1.0 / 3},
                                         Case{Model::kIid, 1.0 / 4},
                                         Case{Model::kIid, 1.0 / 8},
                                         Case{Model::kAccumulating, 1.0 / 2},
                                         Case{Model::kAccumulating, 1.0 / 3},
                                         Case{Model::kAccumulating, 1.0 / 4},
                                         Case{Model::kAccumulating, 1.0 / 8}),
                         case_name);

// On a perfectly steady motion the gate settles to keeping exactly every 1/F-th frame and tau to
// one sawtooth of height g(1 - F).
TEST(KeepBudget, SettlesToAPeriodicKeepOnConstantMotion) {
  KeepBudget budget(with_fraction(0.25));
  double accumulated = 0.0;
  std::vector<int> kept;
  double lo = kInf, hi = -kInf;
  for (int i = 0; i < 3000; ++i) {
    accumulated += 1.0;
    BudgetInput in;
    in.measure = accumulated;
    const BudgetDecision d = budget.decide(in);
    if (d.keep) accumulated = 0.0;
    kept.push_back(d.keep);
    if (i >= 2000) {
      lo = std::min(lo, std::log(budget.tau()));
      hi = std::max(hi, std::log(budget.tau()));
    }
  }
  for (int i = 2000; i < 3000; ++i) {
    EXPECT_EQ(kept[std::size_t(i)], kept[std::size_t(i - 4)]) << i;
  }
  int n = 0;
  for (int i = 2000; i < 3000; ++i) n += kept[std::size_t(i)];
  EXPECT_EQ(n, 250);
  EXPECT_LE(hi - lo, 0.1 * 0.75 + 1e-9);
}

// The budget identity of the header: with a constant gain and no clamp or snap, the kept count
// minus the budget equals the change of ln tau over g, exactly, whatever the stream.
TEST(KeepBudget, KeptCountMinusBudgetIsTheChangeOfLogTauOverGain) {
  KeepBudgetOptions o = with_fraction(1.0 / 3);
  o.warmup_gain = 0.0;
  o.snap_on_max_gap = false;
  o.tau_initial = 1.0;
  o.tau_min = 1e-300;
  o.tau_max = kInf;
  o.max_gap_frames = 1000000;
  KeepBudget budget(o);
  MeasureStream stream(Model::kAccumulating, 5);
  (void)budget.decide(BudgetInput{});  // first frame: not charged
  double budget_sum = 0.0;
  const double log_tau_start = std::log(budget.tau());
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> battery(0.0, 1.0);
  for (int i = 0; i < 5000; ++i) {
    BudgetInput in;
    in.measure = stream.next(i < 2500 ? 1.0 : 3.0);
    in.state_of_charge = battery(rng);  // F_eff moves every frame
    const BudgetDecision d = budget.decide(in);
    ASSERT_TRUE(d.charged);
    budget_sum += d.keep_fraction;
    if (d.keep) stream.kept();
  }
  const double lhs = static_cast<double>(budget.charged_kept()) - budget_sum;
  const double rhs = (std::log(budget.tau()) - log_tau_start) / o.gain;
  EXPECT_NEAR(lhs, rhs, 1e-6);
  EXPECT_LT(std::abs(lhs) / 5000.0, 0.005);  // so the kept fraction is within 0.005 of the budget
}

// A run of frames whose motion is 10x larger is kept far above the budget for a while: the budget
// is a long-run one and hard stretches get their frames. Averaged over five seeds.
TEST(KeepBudget, KeepsABurstOfHardFrames) {
  constexpr std::size_t kBurst = 1000;
  constexpr std::size_t kLength = 30;
  for (const Model model : {Model::kIid, Model::kAccumulating}) {
    for (const double f : {1.0 / 2, 1.0 / 4, 1.0 / 8}) {
      double during = 0.0;
      double first_kept = 0.0;  // at least one of the first two burst frames kept
      for (std::uint32_t seed = 1; seed <= 5; ++seed) {
        KeepBudget budget(with_fraction(f));
        MeasureStream stream(model, seed);
        const Trace r = simulate(budget, stream, kBurst + kLength, [&](std::size_t i) {
          return i >= kBurst ? 10.0 : 1.0;
        });
        during += r.fraction(kBurst, kBurst + kLength) / 5.0;
        first_kept += std::max(r.kept[kBurst], r.kept[kBurst + 1]) / 5.0;
      }
      std::printf("[ measured ] %s F=%.4f kept during a %zu-frame 10x burst: %.3f (%.1fx F)\n",
                  name_of(model),
                  f,
                  kLength,
                  during,
                  during / f);
      EXPECT_GE(during, std::min(0.9, 2.5 * f)) << name_of(model) << " F=" << f;
      EXPECT_EQ(first_kept, 1.0) << "one of the first two burst frames is kept, " << name_of(model)
                                 << " F=" << f;
      if (model == Model::kIid) {
        EXPECT_GE(during, 0.75) << "a memoryless 10x burst is kept nearly whole, F=" << f;
      }
    }
  }
}

TEST(KeepBudget, NeverWaitsLongerThanTheMaxGap) {
  KeepBudgetOptions o = with_fraction(0.25);  // max gap ceil(4 / 0.25) = 16 frames
  KeepBudget budget(o);
  BudgetInput in;
  in.measure = 1.0;
  (void)budget.decide(in);  // first frame
  (void)budget.decide(in);  // sets tau = 1, kept
  in.measure = 0.0;         // nothing moves any more
  std::int64_t gap = 0;
  int max_gap_keeps = 0;
  for (int i = 0; i < 2000; ++i) {
    const BudgetDecision d = budget.decide(in);
    EXPECT_EQ(d.max_gap_frames, 16);
    EXPECT_LE(d.gap_frames, 16);
    gap = d.keep ? 0 : gap + 1;
    EXPECT_LT(gap, 16);
    if (d.reason == BudgetReason::kMaxGap) ++max_gap_keeps;
  }
  EXPECT_EQ(max_gap_keeps, 2000 / 16);
  // max_gap_frames caps the period-derived gap.
  o.max_gap_frames = 5;
  KeepBudget capped(o);
  EXPECT_EQ(capped.decide(in).max_gap_frames, 5);
}

TEST(KeepBudget, MaxGapKeepDropsTauToTheLargestMeasureOfTheGap) {
  KeepBudgetOptions o = with_fraction(0.5);  // max gap 8
  o.tau_initial = 100.0;
  o.warmup_gain = 0.0;
  KeepBudget budget(o);
  BudgetInput in;
  (void)budget.decide(in);  // first frame
  const double measures[] = {1.0, 3.0, 2.0, 1.0, 0.5, 1.0, 2.5, 1.5};
  BudgetDecision d;
  for (const double m : measures) {
    in.measure = m;
    d = budget.decide(in);
  }
  EXPECT_EQ(d.reason, BudgetReason::kMaxGap);
  EXPECT_DOUBLE_EQ(budget.tau(), 3.0);
  // Without the snap tau only takes the controller's step.
  o.snap_on_max_gap = false;
  KeepBudget plain(o);
  (void)plain.decide(BudgetInput{});
  for (const double m : measures) {
    in.measure = m;
    d = plain.decide(in);
  }
  EXPECT_EQ(d.reason, BudgetReason::kMaxGap);
  EXPECT_NEAR(std::log(plain.tau()), std::log(100.0) - 7 * 0.1 * 0.5 + 0.1 * 0.5, 1e-12);
}

TEST(KeepBudget, UnmeasuredFramesAreThrottledAtTheBudget) {
  KeepBudget budget(with_fraction(0.4));
  int kept = 0;
  for (int i = 0; i < 1001; ++i) {
    const BudgetDecision d = budget.decide(BudgetInput{});  // measure NaN
    if (i == 0) continue;                                   // the first frame
    kept += d.keep;
    EXPECT_FALSE(d.charged);
    EXPECT_EQ(d.reason, d.keep ? BudgetReason::kThrottle : BudgetReason::kUnmeasured);
  }
  EXPECT_EQ(kept, 400);
  EXPECT_TRUE(std::isnan(budget.tau()));
  EXPECT_EQ(budget.charged(), 0);
}

TEST(KeepBudget, UnmeasuredFramesDoNotMoveTau) {
  KeepBudget budget(with_fraction(0.25));
  MeasureStream stream(Model::kAccumulating, 2);
  (void)simulate(budget, stream, 500);
  const double tau = budget.tau();
  for (const double bad : {kNaN, -1.0, -kInf}) {
    BudgetInput in;
    in.measure = bad;
    const BudgetDecision d = budget.decide(in);
    EXPECT_FALSE(d.charged);
    EXPECT_TRUE(d.reason == BudgetReason::kThrottle || d.reason == BudgetReason::kUnmeasured);
  }
  EXPECT_EQ(budget.tau(), tau);
  // The throttle counts the frames already waited since the last kept frame.
  KeepBudget fresh(with_fraction(0.25));
  BudgetInput in;
  in.measure = 1.0;
  (void)fresh.decide(in);  // first
  (void)fresh.decide(in);  // tau = 1, kept
  in.measure = 0.1;
  EXPECT_FALSE(fresh.decide(in).keep);
  EXPECT_FALSE(fresh.decide(in).keep);
  EXPECT_FALSE(fresh.decide(in).keep);
  in.measure = kNaN;
  const BudgetDecision d = fresh.decide(in);  // 4th frame since the kept one: 4 * 0.25 = 1
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, BudgetReason::kThrottle);
}

TEST(KeepBudget, InfiniteMeasureIsKeptAndZeroCannotSetTheScale) {
  KeepBudget budget(with_fraction(0.5));
  BudgetInput in;
  in.measure = 0.0;
  (void)budget.decide(in);
  const BudgetDecision zero = budget.decide(in);
  EXPECT_TRUE(std::isnan(budget.tau()));
  EXPECT_FALSE(zero.charged);
  in.measure = 2.0;
  (void)budget.decide(in);
  EXPECT_GT(budget.tau(), 0.0);
  in.measure = kInf;
  const BudgetDecision inf = budget.decide(in);
  EXPECT_TRUE(inf.keep);
  EXPECT_EQ(inf.reason, BudgetReason::kThreshold);
  EXPECT_TRUE(std::isfinite(budget.tau()));
}

TEST(KeepBudget, BatteryAndBacklogScaleTheBudget) {
  KeepBudgetOptions o = with_fraction(0.5);  // knee 0.3, min scale 0.5, backlog 0.5, floor 0.25
  const KeepBudget budget(o);
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(1.0, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(0.3, 0.0), 0.5);     // at the knee
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(0.15, 0.0), 0.375);  // s = 0.75
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(0.0, 0.0), 0.25);    // s = 0.5
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(1.0, 1.0), 0.25);    // full queue: half
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(1.0, 0.5), 0.375);
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(0.0, 1.0), 0.125);  // the floor 0.25 * F
  o.backlog_weight = 1.0;
  const KeepBudget full_weight(o);
  EXPECT_DOUBLE_EQ(full_weight.effective_keep_fraction(1.0, 1.0), 0.125);  // floor, not 0
}

TEST(KeepBudget, BadBatteryAndBacklogValuesHaveDocumentedFallbacks) {
  KeepBudgetOptions o = with_fraction(0.5);
  const KeepBudget budget(o);
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(kNaN, 0.0), 0.5);   // unknown: as stated
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(-0.2, 0.0), 0.5);   // negative: unknown
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(7.0, 0.0), 0.5);    // > 1: 1
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(1.0, kNaN), 0.25);  // backlog NaN: full
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(1.0, -3.0), 0.5);   // clamped to 0
  EXPECT_DOUBLE_EQ(budget.effective_keep_fraction(1.0, 3.0), 0.25);   // clamped to 1
  o.unknown_state_of_charge = 0.0;  // a user who reads "no reading" as "empty"
  const KeepBudget cautious(o);
  EXPECT_DOUBLE_EQ(cautious.effective_keep_fraction(kNaN, 0.0), 0.25);
}

TEST(KeepBudget, LowBatteryLowersTheKeptFraction) {
  KeepBudget budget(with_fraction(0.5));
  MeasureStream stream(Model::kAccumulating, 4);
  Trace r;
  for (int i = 0; i < 3000; ++i) {
    BudgetInput in;
    in.measure = stream.next(1.0);
    in.state_of_charge = i < 1500 ? 1.0 : 0.0;
    const BudgetDecision d = budget.decide(in);
    if (d.keep) stream.kept();
    r.kept.push_back(d.keep);
  }
  EXPECT_NEAR(r.fraction(500, 1500), 0.5, 0.02);
  EXPECT_NEAR(r.fraction(2000, 3000), 0.25, 0.02);
}

TEST(KeepBudget, ForcedKeepsCountAgainstTheBudgetByDefault) {
  // A tracking guard forcing every 7th frame (14 % of the stream): the total still holds F.
  for (const double f : {1.0 / 3.0, 0.25}) {
    KeepBudget budget(with_fraction(f));
    MeasureStream stream(Model::kAccumulating, 11);
    double kept = 0.0;
    for (int i = 0; i < 1500; ++i) {
      BudgetInput in;
      in.measure = stream.next(1.0);
      in.force_keep = i % 7 == 3;
      const BudgetDecision d = budget.decide(in);
      if (d.keep) stream.kept();
      if (i >= 300) kept += d.keep;
    }
    EXPECT_NEAR(kept / 1200.0, f, 0.02) << "F = " << f;
  }
}

TEST(KeepBudget, ForcedAndScaledFramesAreOutsideTheBudgetWhenNotCharged) {
  KeepBudgetOptions options = with_fraction(0.25);
  options.charge_forced = false;
  KeepBudget budget(options);
  MeasureStream stream(Model::kAccumulating, 6);
  (void)simulate(budget, stream, 500);
  const double tau = budget.tau();
  const std::int64_t charged = budget.charged();
  BudgetInput in;
  in.measure = 0.0;
  in.force_keep = true;
  BudgetDecision d = budget.decide(in);
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, BudgetReason::kForced);
  EXPECT_FALSE(d.charged);
  in.force_keep = false;
  in.tau_scale = 0.5;
  in.measure = 0.6 * tau;
  d = budget.decide(in);
  EXPECT_DOUBLE_EQ(d.tau, 0.5 * tau);
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, BudgetReason::kThreshold);
  EXPECT_FALSE(d.charged);
  in.tau_scale = kNaN;  // NaN scale: 1
  in.measure = 0.6 * tau;
  d = budget.decide(in);
  EXPECT_FALSE(d.keep);
  EXPECT_TRUE(d.charged);
  EXPECT_EQ(budget.charged(), charged + 1);
}

TEST(KeepBudget, TauCapBoundsTauWithoutWindingUp) {
  KeepBudget budget(with_fraction(0.25));
  MeasureStream stream(Model::kAccumulating, 8);
  (void)simulate(budget, stream, 1000);
  const double free_tau = budget.tau();
  const double cap = 0.3 * free_tau;
  std::vector<int> kept;
  for (int i = 0; i < 1000; ++i) {
    BudgetInput in;
    in.measure = stream.next(1.0);
    in.tau_cap = cap;
    const BudgetDecision d = budget.decide(in);
    EXPECT_LE(d.tau, cap);
    EXPECT_LE(budget.tau(), cap * (1 + 1e-12));
    if (d.keep) stream.kept();
  }
  // The cap lifted: tau climbs back from the cap (not from a wound-up value) to the free level.
  Trace after = simulate(budget, stream, 1500);
  EXPECT_LE(after.tau.front(), cap * std::exp(0.1));
  EXPECT_NEAR(std::log(after.tau.back() / free_tau), 0.0, 0.5);
  // A NaN or negative cap is 0: every measured frame is kept.
  BudgetInput in;
  in.measure = 0.0;
  in.tau_cap = kNaN;
  EXPECT_TRUE(budget.decide(in).keep);
  in.tau_cap = -1.0;
  EXPECT_TRUE(budget.decide(in).keep);
}

TEST(KeepBudget, FirstFrameResetAndRestart) {
  KeepBudget budget(with_fraction(0.5));
  BudgetInput in;
  in.measure = 0.0;
  BudgetDecision d = budget.decide(in);
  EXPECT_TRUE(d.keep);
  EXPECT_EQ(d.reason, BudgetReason::kFirstFrame);
  EXPECT_EQ(d.gap_frames, 0);
  MeasureStream stream(Model::kAccumulating, 1);
  (void)simulate(budget, stream, 200);
  const double tau = budget.tau();
  budget.reset();
  d = budget.decide(in);
  EXPECT_EQ(d.reason, BudgetReason::kFirstFrame);
  EXPECT_EQ(budget.tau(), tau);  // the measure's scale is kept
  budget.restart();
  EXPECT_TRUE(std::isnan(budget.tau()));
  EXPECT_EQ(budget.frames(), 0);
  EXPECT_EQ(budget.decide(in).reason, BudgetReason::kFirstFrame);
}

TEST(KeepBudget, RejectsAKeepFractionOutsideZeroToOne) {
  for (const double f : {0.0, -0.5, 1.5, kNaN, kInf}) {
    EXPECT_THROW(KeepBudget{with_fraction(f)}, std::invalid_argument) << f;
  }
  EXPECT_NO_THROW(KeepBudget{with_fraction(1.0)});
  KeepBudget budget(with_fraction(0.5));
  EXPECT_FALSE(budget.set_keep_fraction(0.0));
  EXPECT_FALSE(budget.set_keep_fraction(kNaN));
  EXPECT_EQ(budget.keep_fraction(), 0.5);
  EXPECT_TRUE(budget.set_keep_fraction(0.125));
  EXPECT_EQ(budget.keep_fraction(), 0.125);
}

TEST(KeepBudget, ValidateNamesEveryBrokenField) {
  KeepBudgetOptions o;
  o.keep_fraction = 2.0;
  o.battery_knee = 0.0;
  o.battery_min_scale = kNaN;
  o.unknown_state_of_charge = 1.5;
  o.backlog_weight = -1.0;
  o.min_budget_scale = 0.0;
  o.gain = 0.0;
  o.warmup_gain = -1.0;
  o.tau_min = 2.0;
  o.tau_max = 1.0;
  o.tau_initial = 0.5;
  o.max_gap_frames = 0;
  o.max_gap_periods = 0.5;
  try {
    o.validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* field : {"keep_fraction",
                              "battery_knee",
                              "battery_min_scale",
                              "unknown_state_of_charge",
                              "backlog_weight",
                              "min_budget_scale",
                              "gain",
                              "warmup_gain",
                              "tau_min",
                              "tau_initial",
                              "max_gap_frames",
                              "max_gap_periods"}) {
      EXPECT_NE(what.find(std::string("KeepBudgetOptions.") + field), std::string::npos)
          << field << " in:\n"
          << what;
    }
  }
  EXPECT_NO_THROW(KeepBudgetOptions{}.validate());
}

TEST(KeepBudget, KeepFractionForRateConvertsAndClamps) {
  EXPECT_DOUBLE_EQ(keep_fraction_for_rate(10.0, 30.0), 1.0 / 3);
  EXPECT_DOUBLE_EQ(keep_fraction_for_rate(60.0, 30.0), 1.0);
  EXPECT_THROW((void)keep_fraction_for_rate(0.0, 30.0), std::invalid_argument);
  EXPECT_THROW((void)keep_fraction_for_rate(10.0, kNaN), std::invalid_argument);
  try {
    (void)keep_fraction_for_rate(-1.0, 0.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("slam_rate_hz"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("stream_rate_hz"), std::string::npos);
  }
}

TEST(KeepBudget, ReasonNamesAreStable) {
  EXPECT_STREQ(to_string(BudgetReason::kFirstFrame), "first_frame");
  EXPECT_STREQ(to_string(BudgetReason::kForced), "forced");
  EXPECT_STREQ(to_string(BudgetReason::kThreshold), "threshold");
  EXPECT_STREQ(to_string(BudgetReason::kMaxGap), "max_gap");
  EXPECT_STREQ(to_string(BudgetReason::kThrottle), "throttle");
  EXPECT_STREQ(to_string(BudgetReason::kBelowThreshold), "below_threshold");
  EXPECT_STREQ(to_string(BudgetReason::kUnmeasured), "unmeasured");
}

// ---- BudgetRule::kPath: the measure is each frame's step; the weighed steps add up to 1 / F ----

KeepBudgetOptions path_options(double keep_fraction) {
  KeepBudgetOptions o;
  o.rule = BudgetRule::kPath;
  o.keep_fraction = keep_fraction;
  o.backlog_weight = 0.0;
  return o;
}

BudgetDecision step(KeepBudget& budget, double measure) {
  BudgetInput in;
  in.measure = measure;
  in.state_of_charge = 1.0;
  return budget.decide(in);
}

TEST(KeepBudgetPath, ConstantStepsAreTheThrottle) {
  // Constant steps weigh 1 each: every K-th frame, but for an occasional gap of K - 1. The trim's
  // in-period swing (ln lambda falls by g (1 - F) between two keeps) leaves each keep a carry of
  // about g (1 - F) K, which adds up to one extra keep every 1 / (g (1 - F) K) periods (measured:
  // 1 of 200 gaps at K = 2, 4 of 50 at K = 8). Documented in keep_budget.hpp; the gate-eval tables
  // were measured with it.
  for (const int k : {2, 3, 4, 8}) {
    KeepBudget budget(path_options(1.0 / k));
    std::vector<int> kept;
    for (int i = 0; i < 400; ++i) {
      if (step(budget, 0.7).keep) kept.push_back(i);
    }
    ASSERT_GT(kept.size(), 10u);
    std::size_t at_k = 0;
    for (std::size_t j = 1; j < kept.size(); ++j) {
      const int gap = kept[j] - kept[j - 1];
      EXPECT_TRUE(gap == k || gap == k - 1) << "K = " << k << " at keep " << j << ": gap " << gap;
      at_k += gap == k;
    }
    EXPECT_GE(double(at_k), 0.9 * double(kept.size() - 1)) << "K = " << k;
    EXPECT_NEAR(double(kept.size()), 400.0 / k, 0.03 * 400.0 / k + 1.0) << "K = " << k;
  }
}

TEST(KeepBudgetPath, HoldsTheKeepFractionOnRandomSteps) {
  for (const double f : {0.5, 1.0 / 3, 0.25, 0.125}) {
    KeepBudget budget(path_options(f));
    MeasureStream steps(Model::kIid, 21);
    int kept = 0;
    constexpr int kN = 3000;
    for (int i = 0; i < kN; ++i) kept += step(budget, steps.next(1.0)).keep;
    EXPECT_NEAR(double(kept) / kN, f, 0.01) << "F = " << f;
  }
}

TEST(KeepBudgetPath, AFastStretchGetsFramesInProportionToItsSteps) {
  // 200 slow frames (step 1), 40 fast ones (step 3), repeated: within the mean's window the fast
  // frames get about 3x the share of the slow ones, and the budget holds over the whole.
  KeepBudget budget(path_options(0.25));
  double slow = 0, slow_kept = 0, fast = 0, fast_kept = 0;
  for (int i = 0; i < 2400; ++i) {
    const bool is_fast = i % 240 >= 200;
    const bool keep = step(budget, is_fast ? 3.0 : 1.0).keep;
    if (i < 480) continue;
    (is_fast ? fast : slow) += 1;
    (is_fast ? fast_kept : slow_kept) += keep;
  }
  EXPECT_NEAR((fast_kept + slow_kept) / (fast + slow), 0.25, 0.01);
  EXPECT_NEAR((fast_kept / fast) / (slow_kept / slow), 3.0, 0.35)
      << "fast " << fast_kept << "/" << fast << ", slow " << slow_kept << "/" << slow;
}

TEST(KeepBudgetPath, ASingleSpikeSpendsAtMostOnePeriodMore) {
  KeepBudget budget(path_options(0.25));
  for (int i = 0; i < 400; ++i) (void)step(budget, 1.0);
  int kept = 0;
  (void)step(budget, 1e6);  // an exposure step: weighs max_step_weight = 4, one period
  for (int i = 0; i < 8; ++i) kept += step(budget, 1.0).keep;
  EXPECT_LE(kept, 3);  // the spike's carry is at most one period: <= 1 extra keep over the 2 due
}

TEST(KeepBudgetPath, UnmeasuredStepsWeighOneAndForcedKeepsAreCharged) {
  KeepBudget budget(path_options(1.0 / 3));
  int kept = 0;
  for (int i = 0; i < 300; ++i) kept += step(budget, kNaN).keep;
  EXPECT_NEAR(kept, 100, 2);  // the throttle at F

  KeepBudget forced(path_options(1.0 / 3));
  kept = 0;
  for (int i = 0; i < 600; ++i) {
    BudgetInput in;
    in.measure = 1.0;
    in.force_keep = i % 10 == 0;
    kept += forced.decide(in).keep;
  }
  EXPECT_NEAR(kept, 200, 8);  // forced keeps count against the budget by default
}

TEST(KeepBudgetPath, ReportsThePathAndThePeriod) {
  KeepBudget budget(path_options(0.5));
  (void)step(budget, 1.0);                  // first frame
  const BudgetDecision d = step(budget, 1.0);  // weight 1: P = 1 of 2
  EXPECT_FALSE(d.keep);
  EXPECT_DOUBLE_EQ(d.level, 1.0);
  EXPECT_DOUBLE_EQ(d.tau, 2.0);
  EXPECT_TRUE(std::isnan(budget.tau()));
  KeepBudgetOptions bad = path_options(0.5);
  bad.path_window_frames = 0;
  bad.max_step_weight = kNaN;
  bad.path_trim_gain = 2.0;
  try {
    bad.validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const char* field : {"path_window_frames", "max_step_weight", "path_trim_gain"}) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

TEST(KeepBudget, DecideDoesNotAllocate) {
  KeepBudget budget(KeepBudgetOptions{});
  MeasureStream stream(Model::kAccumulating, 12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // The counter sees allocations (a volatile pointer keeps the compiler from eliding this pair).
  static std::vector<int>* volatile probe = nullptr;
  const long probe_before = g_allocations.load();
  probe = new std::vector<int>(16);
  delete probe;
  ASSERT_GE(g_allocations.load() - probe_before, 2);
  const long before = g_allocations.load();
  int kept = 0;
  for (int i = 0; i < 20000; ++i) {
    BudgetInput in;
    in.measure = (i % 97 == 0) ? kNaN : stream.next(1.0);
    in.state_of_charge = unit(rng);
    in.backlog = unit(rng);
    in.tau_cap = (i % 500 < 50) ? 0.5 : kInf;
    in.force_keep = i % 301 == 0;
    in.tau_scale = (i % 211 < 5) ? 0.5 : 1.0;
    const BudgetDecision d = budget.decide(in);
    if (d.keep) stream.kept();
    kept += d.keep;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(kept, 0);
}

}  // namespace
}  // namespace slamadapt::policies
