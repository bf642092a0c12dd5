// The budget gate in the runtime: the kept fraction holds the budget on a real frame stream, the
// closed loop from SLAM's tracking quality keeps frames when tracking fails, and bad budgets are
// refused. Frames come from the synthetic scene (slamadapt::sources, below core).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime_test_fakes.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime {
namespace {

constexpr const char* kStream = "synthetic:handheld?frames=240&width=160&height=120";
constexpr std::int64_t kFrames = 240;

struct Decisions final : RuntimeObserver {
  std::mutex mutex;
  std::vector<FrameDecision> all;
  void on_decision(const FrameDecision& d) override {
    std::lock_guard l(mutex);
    all.push_back(d);
  }
  int count(DecisionReason r) {
    std::lock_guard l(mutex);
    int n = 0;
    for (const auto& d : all) n += d.reason == r;
    return n;
  }
};

/// Every `lose_every`-th processed frame is reported lost; quality NaN unless `report_quality`.
class LossyPipeline final : public slam::Pipeline {
 public:
  LossyPipeline(int lose_every, bool report_quality)
      : lose_every_(lose_every), report_quality_(report_quality) {}
  std::string name() const override { return "lossy"; }
  std::vector<slam::ParamDescription> describe_params() const override { return {}; }
  void start(const slam::ParamSet&, const Eigen::Isometry3d& T) override { pose_ = T; }
  slam::TrackResult process(const Frame& frame) override {
    slam::TrackResult r;
    r.T_world_cam = frame.T_world_cam_gt ? *frame.T_world_cam_gt : pose_;
    const bool lose = lose_every_ > 0 && ++calls_ % lose_every_ == 0;
    r.status = lose ? slam::TrackingStatus::kLost : slam::TrackingStatus::kOk;
    if (report_quality_) r.quality.inlier_fraction = lose ? 0.0 : 0.9;
    return r;
  }
  slam::ApplyResult apply_params(const slam::ParamSet&) override { return {}; }
  slam::ParamSet params() const override { return {}; }
  double render(const Eigen::Isometry3d&, const Intrinsics&, IntensityImage&,
                DepthImage&) const override {
    return 0.0;
  }
  void export_map(const std::string&) const override {}

 private:
  int lose_every_;
  bool report_quality_;
  int calls_ = 0;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

RuntimeOptions budget_options(const std::string& spec, double keep_fraction) {
  RuntimeOptions o;
  o.block_when_full = true;
  o.switching = false;
  apply_gate_spec(spec, o);
  o.gate.budget.keep_fraction = keep_fraction;
  return o;
}

RunSummary run(RuntimeOptions o, std::unique_ptr<slam::Pipeline> pipeline,
               const std::shared_ptr<Decisions>& decisions) {
  Runtime rt(std::move(o), std::move(pipeline), {});
  rt.add_observer(decisions);
  auto source = open_source(kStream);
  return rt.run_source(*source);
}

class BudgetGate : public ::testing::TestWithParam<std::string> {};

TEST_P(BudgetGate, HoldsTheKeepFractionOnARealStream) {
  for (const double f : {0.5, 0.25}) {
    auto decisions = std::make_shared<Decisions>();
    const RunSummary s =
        run(budget_options(GetParam(), f), std::make_unique<test::QuietPipeline>(), decisions);
    ASSERT_EQ(s.counters.frames_in, std::uint64_t(kFrames));
    EXPECT_EQ(s.counters.processed, s.counters.kept_by_gate);
    // The handheld camera speeds up over its first ~60 frames (the measure's scale grows ~4x), which
    // an integral controller follows with a lag, keeping more meanwhile (documented in
    // keep_budget.hpp); after that the budget holds.
    std::lock_guard l(decisions->mutex);
    int measured = 0, kept_late = 0, late = 0;
    for (const auto& d : decisions->all) {
      measured += std::isfinite(d.gate_measure);
      if (d.index >= kFrames / 2) {
        ++late;
        kept_late += d.kept;
      }
    }
    EXPECT_NEAR(double(kept_late) / late, f, 0.08) << GetParam() << " at F = " << f;
    EXPECT_LT(double(s.counters.kept_by_gate) / double(kFrames), f + 0.2) << GetParam() << " at F = " << f;
    EXPECT_GT(measured, 100) << GetParam();
  }
}

// photometric: the image itself; flow: the motion SLAM predicts (QuietPipeline reports ground
// truth); a combination of two; the paper's KL. (align is left out: at 160x120 its pyramid has too
// few pixels and it is never measured; the budget then throttles. It is tested at 640x480 in
// tests/unit/divergence/.)
INSTANTIATE_TEST_SUITE_P(Measures, BudgetGate,
                         ::testing::Values("budget:photometric", "budget:flow",
                                           "budget:photometric+flow", "budget:intensity_kl",
                                           "budget:photometric@path", "budget:flow@path"));

// @path adds up the frame-to-frame measure since the last keep, so the frames follow the motion
// travelled. On the alternating scene (4 s slow, then 2 s with the path at 5x the speed, repeating;
// the rotation keeps its pace, so the measures grow 1.4-2.7x, not 5x) the fast stretches must get
// a clearly larger share of the kept frames than the slow ones, and a larger one than the threshold
// rule gives them on the same measure, at the same budget.
struct FastSlowShare {
  double fast = 0, slow = 0, all = 0;
};
FastSlowShare fast_slow_share(const std::string& spec) {
  constexpr std::int64_t kCycle = 180, kSlow = 120, kCycles = 3;  // 30 Hz: 4 s slow + 2 s fast
  auto decisions = std::make_shared<Decisions>();
  Runtime rt(budget_options(spec, 1.0 / 3), std::make_unique<test::QuietPipeline>(), {});
  rt.add_observer(decisions);
  auto source = open_source("synthetic:alternating?frames=" + std::to_string(kCycle * kCycles) +
                            "&width=160&height=120");
  const RunSummary s = rt.run_source(*source);
  EXPECT_EQ(s.counters.frames_in, std::uint64_t(kCycle * kCycles));
  std::lock_guard l(decisions->mutex);
  double slow = 0, slow_kept = 0, fast = 0, fast_kept = 0;
  for (const auto& d : decisions->all) {
    if (d.index < kCycle) continue;  // the first cycle: warm-up
    const bool is_fast = d.index % kCycle >= kSlow;
    (is_fast ? fast : slow) += 1;
    (is_fast ? fast_kept : slow_kept) += d.kept;
  }
  return {fast_kept / fast, slow_kept / slow,
          double(s.counters.kept_by_gate) / double(kCycle * kCycles)};
}

TEST(BudgetGate, PathSpendsTheBudgetWhereTheCameraMoves) {
  const FastSlowShare path = fast_slow_share("budget:geometric@path");
  const FastSlowShare threshold = fast_slow_share("budget:geometric");
  EXPECT_NEAR(path.all, 1.0 / 3, 0.05);
  EXPECT_GT(path.fast, 1.5 * path.slow) << "fast " << path.fast << ", slow " << path.slow;
  EXPECT_GT(path.fast / path.slow, threshold.fast / threshold.slow)
      << "path " << path.fast << " / " << path.slow << ", threshold " << threshold.fast << " / "
      << threshold.slow;
}

TEST(BudgetGate, KeepsFramesAfterTrackingIsLost) {
  auto decisions = std::make_shared<Decisions>();
  const RunSummary s = run(budget_options("budget:photometric@guard", 0.25),
                           std::make_unique<LossyPipeline>(5, true), decisions);
  EXPECT_GT(decisions->count(DecisionReason::kTrackingGuard), 0);
  EXPECT_GT(s.counters.tracking_lost, 0u);
}

TEST(BudgetGate, APipelineWithoutQualityLeavesTheBudgetAlone) {
  auto decisions = std::make_shared<Decisions>();
  const RunSummary s = run(budget_options("budget:photometric@guard", 0.25),
                           std::make_unique<LossyPipeline>(0, false), decisions);
  EXPECT_EQ(decisions->count(DecisionReason::kTrackingGuard), 0);
  EXPECT_LT(double(s.counters.kept_by_gate) / double(kFrames), 0.25 + 0.2);
}

TEST(BudgetGate, RefusesABudgetOutsideZeroToOne) {
  for (const double f : {0.0, -0.5, 1.5, std::nan("")}) {
    try {
      Runtime rt(budget_options("budget", f), std::make_unique<test::QuietPipeline>(), {});
      ADD_FAILURE() << "keep fraction " << f << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("keep_fraction"), std::string::npos) << e.what();
    }
  }
}

TEST(GateSpec, ParsesEveryModeAndRefusesBadSpecs) {
  RuntimeOptions o;
  apply_gate_spec("fixed:3:2", o);
  EXPECT_EQ(o.gate.mode, policies::GateMode::kFixedRate);
  EXPECT_EQ(o.gate.keep_every, 3);
  EXPECT_EQ(o.gate.keep_phase, 2);
  EXPECT_EQ(gate_spec(o), "fixed:3:2");
  apply_gate_spec("budget:photometric+flow", o);
  EXPECT_EQ(o.gate.mode, policies::GateMode::kBudget);
  EXPECT_EQ(gate_spec(o), "budget:photometric+flow");
  EXPECT_FALSE(o.gate.tracking_guard);
  apply_gate_spec("budget:align@guard", o);
  EXPECT_TRUE(o.gate.tracking_guard);
  EXPECT_EQ(gate_spec(o), "budget:align@guard");
  EXPECT_EQ(o.gate.budget.rule, policies::BudgetRule::kThreshold);
  apply_gate_spec("budget:photometric@guard@path", o);
  EXPECT_TRUE(o.gate.tracking_guard);
  EXPECT_EQ(o.gate.budget.rule, policies::BudgetRule::kPath);
  EXPECT_EQ(gate_spec(o), "budget:photometric@path@guard");
  apply_gate_spec("budget@path", o);
  EXPECT_FALSE(o.gate.tracking_guard);
  EXPECT_EQ(o.gate.budget.rule, policies::BudgetRule::kPath);
  apply_gate_spec("every", o);
  EXPECT_EQ(gate_spec(o), "every");
  for (const char* bad : {"fixed:0", "fixed:3:3", "fixed:2x", "budget:nope", "sometimes", "",
                          "every@guard", "fixed:2@path", "budget@path@path", "budget@fast"}) {
    EXPECT_THROW(apply_gate_spec(bad, o), std::invalid_argument) << bad;
  }
}


// A profile measured at a budget (profile file `keep_fraction:`) runs at it while it is active.
TEST(BudgetGate, HoldsTheActiveProfilesOwnKeepFraction) {
  for (const bool own : {true, false}) {
    RuntimeOptions o = budget_options("budget:photometric", 0.5);
    o.profile_keep_fractions = own;
    profiles::Profile p;
    p.name = "measured-at-a-quarter";
    p.ms_bound = {1.0, 1.0};
    p.metrics.ate_m = 0.01;
    p.metrics.time_per_frame_ms = 1.0;
    p.keep_fraction = 0.25;
    auto decisions = std::make_shared<Decisions>();
    Runtime rt(o, std::make_unique<test::QuietPipeline>(), {p});
    rt.add_observer(decisions);
    auto source = open_source(kStream);
    (void)rt.run_source(*source);
    std::lock_guard l(decisions->mutex);
    int kept_late = 0, late = 0;
    for (const auto& d : decisions->all) {
      if (d.index < kFrames / 2) continue;
      ++late;
      kept_late += d.kept;
      EXPECT_DOUBLE_EQ(d.keep_fraction, own ? 0.25 : 0.5) << "frame " << d.index;
    }
    EXPECT_NEAR(double(kept_late) / late, own ? 0.25 : 0.5, 0.08) << "own " << own;
  }
}

}  // namespace
}  // namespace slamadapt::runtime
