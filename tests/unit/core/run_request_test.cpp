// resolve_run, the one rule that merges a request with a profile file, and the parsers of every
// name a run takes, each beside its type's to_string: parse(to_string(x)) == x.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"

namespace {

using namespace slamadapt;
using runtime::RunRequest;

TEST(RunRequestParsers, EveryNameRoundTrips) {
  for (auto v : {policies::ThresholdLaw::kPower, policies::ThresholdLaw::kLinear,
                 policies::ThresholdLaw::kConstant}) {
    EXPECT_EQ(policies::parse_threshold_law(policies::to_string(v)), v);
  }
  EXPECT_FALSE(policies::parse_threshold_law("custom"));  // a custom law is code
  for (auto v : {policies::CostMetric::kTimePerFrame, policies::CostMetric::kEnergyPerFrame}) {
    EXPECT_EQ(policies::parse_cost_metric(policies::to_string(v)), v);
  }
  for (auto v : {policies::DivergenceStatistic::kRaw, policies::DivergenceStatistic::kWindowQuantile}) {
    EXPECT_EQ(policies::parse_divergence_statistic(policies::to_string(v)), v);
  }
  EXPECT_EQ(policies::parse_divergence_statistic("quantile"),
            policies::DivergenceStatistic::kWindowQuantile);
  for (auto v : {policies::DivergenceStride::kKept, policies::DivergenceStride::kConsecutive}) {
    EXPECT_EQ(policies::parse_divergence_stride(policies::to_string(v)), v);
  }
  for (auto v : {runtime::FaultPolicy::kRestartPipeline, runtime::FaultPolicy::kStop}) {
    EXPECT_EQ(runtime::parse_fault_policy(runtime::to_string(v)), v);
  }
  for (int i = 0; i < runtime::kMeasureCount; ++i) {
    EXPECT_EQ(runtime::parse_measure(runtime::to_string(runtime::Measure(i))), runtime::Measure(i));
  }
  for (const char* bad : {"", "Power", "power ", "energy,time"}) {
    EXPECT_FALSE(policies::parse_threshold_law(bad)) << bad;
    EXPECT_FALSE(policies::parse_cost_metric(bad)) << bad;
    EXPECT_FALSE(runtime::parse_fault_policy(bad)) << bad;
  }
}

TEST(RunRequestParsers, GateSpecsRoundTrip) {
  for (const char* spec : {"divergence", "every", "fixed:3", "fixed:4:2", "budget",
                           "budget:photometric", "budget:align@path", "budget:photometric+flow@guard",
                           "budget:align@path@guard"}) {
    runtime::RuntimeOptions a;
    runtime::apply_gate_spec(spec, a);
    runtime::RuntimeOptions b;
    runtime::apply_gate_spec(runtime::gate_spec(a), b);
    EXPECT_EQ(runtime::gate_spec(b), runtime::gate_spec(a)) << spec;
    EXPECT_EQ(b.gate.mode, a.gate.mode) << spec;
    EXPECT_EQ(b.gate.keep_every, a.gate.keep_every) << spec;
    EXPECT_EQ(b.gate.keep_phase, a.gate.keep_phase) << spec;
    EXPECT_EQ(b.budget_measures, a.budget_measures) << spec;
    EXPECT_EQ(b.gate.budget.rule, a.gate.budget.rule) << spec;
  }
}

TEST(RunRequestParsers, SimulatedBatteryRoundTrips) {
  policies::SimulatedBatteryOptions o;
  o.capacity_j = 120.5;
  o.initial_state_of_charge = 0.3;
  o.idle_power_w = 1.25;
  o.processing_power_w = 7.0;
  const auto back = runtime::parse_simulated_battery(runtime::to_string(o));
  EXPECT_EQ(back.capacity_j, o.capacity_j);
  EXPECT_EQ(back.initial_state_of_charge, o.initial_state_of_charge);
  EXPECT_EQ(back.idle_power_w, o.idle_power_w);
  EXPECT_EQ(back.processing_power_w, o.processing_power_w);
}

profiles::LoadedProfiles file_with(const std::string& gate, const std::string& measure) {
  profiles::LoadedProfiles f;
  f.from = "front.yaml";
  f.run.gate = gate;
  f.run.switch_cost = "energy";
  f.run.down_margin = 0.7;
  f.divergence = profiles::DivergenceInfo::for_window_bounds(
      measure, "depth_kl", policies::DivergenceStride::kKept, policies::StatisticSpec{});
  return f;
}

TEST(ResolveRun, TheFileFillsWhatTheRequestLeavesUnset) {
  const auto r = runtime::resolve_run(RunRequest{}, file_with("budget:photometric", "photometric"));
  EXPECT_EQ(runtime::gate_spec(r.options), "budget:photometric");
  EXPECT_EQ(r.options.switcher.cost, policies::CostMetric::kEnergyPerFrame);
  EXPECT_DOUBLE_EQ(r.options.switcher.down_margin, 0.7);
  EXPECT_EQ(r.options.intensity_measure, runtime::Measure::kPhotometric);
  EXPECT_GE(r.from_file.size(), 4u);
}

TEST(ResolveRun, AnyGateOptionKeepsTheFilesGateOut) {
  RunRequest budget;
  budget.keep_fraction = 0.25;
  const auto b = runtime::resolve_run(budget, file_with("fixed:3", "intensity_kl"));
  EXPECT_EQ(b.options.gate.mode, policies::GateMode::kBudget);
  EXPECT_DOUBLE_EQ(b.options.gate.budget.keep_fraction, 0.25);
  EXPECT_FALSE(b.options.profile_keep_fractions);  // a stated budget wins
  RunRequest tau;
  tau.tau_intensity = runtime::ThresholdRange{0.05, 0.05};
  EXPECT_EQ(runtime::resolve_run(tau, file_with("fixed:3", "intensity_kl")).options.gate.mode,
            policies::GateMode::kDivergence);
}

TEST(ResolveRun, AnotherMeasureThanTheBoundsIsRefusedNamingBoth) {
  RunRequest r;
  r.intensity_measure = runtime::Measure::kIntensityEmd;
  try {
    (void)runtime::resolve_run(r, file_with("", "intensity_kl"));
    FAIL() << "a request in another measure than the bounds was taken";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("front.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("intensity_kl"), std::string::npos) << what;
    EXPECT_NE(what.find("emd"), std::string::npos) << what;
  }
  RunRequest stride;
  stride.switch_stride = policies::DivergenceStride::kConsecutive;
  EXPECT_THROW((void)runtime::resolve_run(stride, file_with("", "intensity_kl")), std::invalid_argument);
}

TEST(ResolveRun, ABadGateInTheFileIsRefusedNamingTheFile) {
  try {
    (void)runtime::resolve_run(RunRequest{}, file_with("budget:nonsense", "intensity_kl"));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("front.yaml: run.gate 'budget:nonsense'"), std::string::npos)
        << e.what();
  }
}

TEST(ResolveRun, BadRequestsAreRefused) {
  RunRequest both;
  both.keep_fraction = 0.5;
  both.max_slam_fps = 10;
  EXPECT_THROW((void)runtime::resolve_run(both), std::invalid_argument);
  RunRequest fixed;
  fixed.gate = "fixed:3";
  fixed.keep_fraction = 0.5;
  EXPECT_THROW((void)runtime::resolve_run(fixed), std::invalid_argument);
  RunRequest depth;
  depth.intensity_measure = runtime::Measure::kDepthKl;
  EXPECT_THROW((void)runtime::resolve_run(depth), std::invalid_argument);
  RunRequest battery;
  battery.battery = "sim:capacity_j=-1";
  EXPECT_THROW((void)runtime::resolve_run(battery), std::invalid_argument);
}

TEST(ResolveRun, SimBatteryIsTheEnergyModel) {
  RunRequest r;
  r.battery = "sim:capacity_j=120,processing_w=9";
  const auto o = runtime::resolve_run(r).options;
  EXPECT_DOUBLE_EQ(o.energy_model.capacity_j, 120.0);
  EXPECT_DOUBLE_EQ(o.energy_model.processing_power_w, 9.0);
  RunRequest live;
  live.realtime = true;
  EXPECT_FALSE(runtime::resolve_run(live).options.block_when_full);
}

}  // namespace

namespace {

TEST(CameraMismatch, SizeExactIntrinsicsWithinTwoPercent) {
  const slamadapt::profiles::CameraInfo file{640, 480, 525, 525, 319.5, 239.5};
  EXPECT_EQ(slamadapt::profiles::camera_mismatch(file, file, "f.yaml"), "");
  EXPECT_EQ(slamadapt::profiles::camera_mismatch(file, {640, 480, 530, 520, 322, 242}, "f.yaml"), "");
  EXPECT_NE(slamadapt::profiles::camera_mismatch(file, {640, 480, 585, 585, 320, 240}, "f.yaml"), "");
  EXPECT_NE(slamadapt::profiles::camera_mismatch(file, {640, 360, 525, 525, 319.5, 179.5}, "f.yaml"), "");
  EXPECT_NE(slamadapt::profiles::camera_mismatch({}, file, "f.yaml").find("does not say"),
            std::string::npos);
}

}  // namespace
