// The runtime's threads and policies working together, with a scripted pipeline at the edge.
#include "slamadapt/runtime/core/runtime.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "recording_observer.hpp"
#include "runtime_test_fakes.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"

namespace slamadapt::runtime {
namespace {

using namespace std::chrono_literals;
using test::fill_frame;
using test::PipelineLog;
using test::PipelineScript;
using test::ScriptedPipeline;

using Recorder = test::RecordingObserver;

RuntimeOptions offline_options() {
  RuntimeOptions o;
  o.block_when_full = true;
  o.gate.max_gap_s = 100.0;
  o.switching = false;
  return o;
}

struct Harness {
  std::shared_ptr<PipelineLog> log = std::make_shared<PipelineLog>();
  std::shared_ptr<Recorder> recorder = std::make_shared<Recorder>();
  std::unique_ptr<Runtime> runtime;

  Harness(RuntimeOptions options, PipelineScript script = {},
          std::vector<profiles::Profile> profiles = {},
          std::unique_ptr<BatteryReader> battery = nullptr) {
    runtime = std::make_unique<Runtime>(options, std::make_unique<ScriptedPipeline>(script, log),
                                        std::move(profiles), std::move(battery));
    runtime->add_observer(recorder);
    runtime->start();
  }
};

void expect_counters_add_up(const FrameCounters& c) {
  EXPECT_EQ(c.frames_in, c.kept_by_gate + c.dropped_below_threshold + c.dropped_input_queue_full +
                             c.dropped_invalid + c.dropped_fixed_rate);
  EXPECT_EQ(c.kept_by_gate, c.processed + c.dropped_slam_queue_full + c.dropped_runtime_stopped);
}

TEST(Runtime, ReferenceIsTheLastKeptFrameSoASlowDriftIsNoticed) {
  Harness h(offline_options());
  Frame f;
  for (int i = 0; i < 60; ++i) {
    fill_frame(f, i, i / 30.0, 0.01 * i);  // consecutive frames differ by 1 % of the low pixels
    ASSERT_NE(h.runtime->push(std::move(f)), PushResult::kRefused);
  }
  const RunSummary s = h.runtime->stop();
  expect_counters_add_up(s.counters);
  int kept_for_divergence = 0;
  for (const auto& d : h.recorder->decisions) {
    if (d.reason != DecisionReason::kIntensityDivergence) continue;
    ++kept_for_divergence;
    // Kept because of the drift since the last kept frame, not because of this frame's change.
    EXPECT_GE(d.delta_I, d.tau_I);
    EXPECT_LT(d.delta_I_consecutive, d.tau_I) << "frame " << d.index;
  }
  EXPECT_GE(kept_for_divergence, 2);
  EXPECT_LT(s.counters.kept_by_gate, 30u);
  EXPECT_EQ(s.counters.processed, s.counters.kept_by_gate);  // offline: nothing lost to queues
}

TEST(Runtime, EveryFrameIsAccountedForAndObserversSeeEveryDecision) {
  RuntimeOptions o = offline_options();
  Harness h(o);
  Frame f;
  for (int i = 0; i < 90; ++i) {
    fill_frame(f, i, i / 30.0, 0.02 * (i % 40), (i % 30 == 29) ? 20 : 0);
    ASSERT_NE(h.runtime->push(std::move(f)), PushResult::kRefused);
  }
  const RunSummary s = h.runtime->stop();
  EXPECT_EQ(s.counters.frames_in, 90u);
  expect_counters_add_up(s.counters);
  EXPECT_EQ(h.recorder->decisions.size(), 90u);
  EXPECT_EQ(h.recorder->poses.size(), s.counters.processed);
  std::set<std::uint64_t> seqs;
  for (const auto& d : h.recorder->decisions) seqs.insert(d.sequence);
  EXPECT_EQ(seqs.size(), 90u);
  // Latency measured for every decision and pose; a pose comes after its decision.
  for (const auto& d : h.recorder->decisions) EXPECT_GT(d.decision_latency_ms, 0.0);
  for (const auto& p : h.recorder->poses) EXPECT_GT(p.pose_latency_ms, 0.0);
  EXPECT_EQ(s.decision_latency_ms.count, 90u);
  // The gate's work per frame, as wall time and as the gate thread's CPU time (never more than
  // the wall time it took, up to the clocks' resolution and the histogram's 1 % bins).
  EXPECT_EQ(s.gate_work_ms.count, 90u);
  EXPECT_EQ(s.gate_cpu_ms.count, 90u);
  EXPECT_GT(s.gate_cpu_ms.total_ms, 0.0);
  EXPECT_LE(s.gate_cpu_ms.total_ms, s.gate_work_ms.total_ms * 1.02 + 0.1);
  EXPECT_EQ(s.pose_latency_ms.count, s.counters.processed);
  for (const auto& p : h.recorder->poses) {
    for (const auto& d : h.recorder->decisions) {
      if (d.sequence == p.sequence) {
        EXPECT_GE(p.pose_latency_ms, d.decision_latency_ms);
      }
    }
  }
  // Events are numbered without gaps and end with kStopped.
  ASSERT_FALSE(h.recorder->events.empty());
  for (std::size_t i = 0; i < h.recorder->events.size(); ++i) {
    EXPECT_EQ(h.recorder->events[i].sequence, i);
  }
  EXPECT_EQ(h.recorder->events.front().kind, EventKind::kStarted);
  EXPECT_EQ(h.recorder->events.back().kind, EventKind::kStopped);
  EXPECT_FALSE(h.recorder->states.back().running);
}

TEST(Runtime, TheStartedEventNamesTheGateAsRun) {
  for (const char* spec : {"divergence", "every", "fixed:3:1", "budget:photometric", "budget"}) {
    RuntimeOptions o = offline_options();
    apply_gate_spec(spec, o);
    Harness h(o);
    (void)h.runtime->stop();
    ASSERT_FALSE(h.recorder->events.empty());
    const AdaptationEvent& started = h.recorder->events.front();
    ASSERT_EQ(started.kind, EventKind::kStarted);
    EXPECT_NE(started.reason.find("; gate " + gate_spec(o) + ";"), std::string::npos)
        << spec << ": " << started.reason;
  }
  RuntimeOptions o = offline_options();
  apply_gate_spec("budget", o);
  EXPECT_EQ(gate_spec(o), "budget:align@path");  // the default budget gate, spelled out
}

TEST(Runtime, LivePushNeverWaitsForASlowPipeline) {
  RuntimeOptions o;
  o.gate.max_gap_s = 100.0;
  o.gate.mode = policies::GateMode::kEveryFrame;
  o.switching = false;
  PipelineScript script;
  script.sleep_ms = 30;
  Harness h(o, script);
  Frame f;
  double worst_push_ms = 0.0;
  for (int i = 0; i < 60; ++i) {
    fill_frame(f, i, i / 30.0, 0.0);
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_NE(h.runtime->push(std::move(f)), PushResult::kRefused);
    worst_push_ms = std::max(
        worst_push_ms,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(2ms);
  }
  const RunSummary s = h.runtime->stop();
  expect_counters_add_up(s.counters);
  EXPECT_GT(s.counters.dropped_slam_queue_full + s.counters.dropped_input_queue_full, 20u);
  EXPECT_LT(worst_push_ms, 10.0);  // a 30 ms pipeline never held the producer up
  EXPECT_EQ(h.recorder->decisions.size(),
            s.counters.frames_in + s.counters.dropped_slam_queue_full +
                s.counters.dropped_runtime_stopped);  // kept-then-dropped frames get two
}

TEST(Runtime, ThrowingStageIsReportedAndPipelineRestarted) {
  RuntimeOptions o = offline_options();
  o.gate.mode = policies::GateMode::kEveryFrame;
  PipelineScript script;
  script.throw_on_index = 10;
  Harness h(o, script);
  Frame f;
  for (int i = 0; i < 30; ++i) {
    fill_frame(f, i, i / 30.0, 0.0);
    ASSERT_NE(h.runtime->push(std::move(f)), PushResult::kRefused);
  }
  const RunSummary s = h.runtime->stop();
  EXPECT_EQ(s.stop_reason, StopReason::kRequested);
  EXPECT_EQ(s.counters.slam_failures, 1u);
  EXPECT_EQ(s.pipeline_restarts, 1u);
  EXPECT_EQ(h.recorder->count(EventKind::kSlamFault), 1);
  EXPECT_EQ(h.recorder->count(EventKind::kPipelineRestarted), 1);
  EXPECT_EQ(s.counters.processed, 30u);  // the run went on after the fault
  EXPECT_EQ(h.log->starts.load(), 2);
  int failed = 0;
  for (const auto& p : h.recorder->poses) failed += p.status == PoseStatus::kFailed;
  EXPECT_EQ(failed, 1);
}

TEST(Runtime, FaultWithStopPolicyEndsTheRunWithASummary) {
  RuntimeOptions o = offline_options();
  o.gate.mode = policies::GateMode::kEveryFrame;
  o.on_slam_fault = FaultPolicy::kStop;
  PipelineScript script;
  script.throw_on_index = 5;
  Harness h(o, script);
  Frame f;
  int refused_at = -1;
  for (int i = 0; i < 200 && refused_at < 0; ++i) {
    fill_frame(f, i, i / 30.0, 0.0);
    if (h.runtime->push(std::move(f)) == PushResult::kRefused) refused_at = i;
  }
  EXPECT_GT(refused_at, 5);  // the runtime stopped taking frames after the fault
  EXPECT_TRUE(h.runtime->stopping());
  const RunSummary s = h.runtime->stop();
  EXPECT_EQ(s.stop_reason, StopReason::kSlamFault);
  EXPECT_NE(s.stop_detail.find("scripted failure"), std::string::npos) << s.stop_detail;
  expect_counters_add_up(s.counters);
  EXPECT_EQ(h.recorder->events.back().kind, EventKind::kStopped);
}

TEST(Runtime, WatchdogReportsAStallWhileItLastsThenRestarts) {
  RuntimeOptions o = offline_options();
  o.gate.mode = policies::GateMode::kEveryFrame;
  o.slam_watchdog_timeout_s = 0.1;
  PipelineScript script;
  script.stall_on_index = 3;
  script.stall_ms = 600;
  Harness h(o, script);
  Frame f;
  for (int i = 0; i < 10; ++i) {
    fill_frame(f, i, i / 30.0, 0.0);
    (void)h.runtime->push(std::move(f));
  }
  // While frame 3 is still stuck, the fault is already reported.
  const auto deadline = std::chrono::steady_clock::now() + 450ms;
  while (h.recorder->count(EventKind::kSlamFault) == 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(h.recorder->count(EventKind::kSlamFault), 1);
  EXPECT_EQ(h.recorder->count(EventKind::kPipelineRestarted), 0);
  const RunSummary s = h.runtime->stop();
  EXPECT_GE(h.recorder->count(EventKind::kSlamFault), 2);  // the stall, then its discarded result
  EXPECT_EQ(h.recorder->count(EventKind::kPipelineRestarted), 1);
  EXPECT_EQ(s.counters.slam_failures, 1u);
  EXPECT_EQ(s.counters.processed, 10u);
}

std::vector<profiles::Profile> two_profiles() {
  profiles::Profile fast;
  fast.name = "fast";
  fast.params["quality"] = std::int64_t{1};
  fast.ms_bound = {0.05, 10.0};
  fast.metrics.ate_m = 0.05;
  fast.metrics.time_per_frame_ms = 5;
  profiles::Profile robust;
  robust.name = "robust";
  robust.params["quality"] = std::int64_t{3};
  robust.ms_bound = {5.0, 10.0};
  robust.metrics.ate_m = 0.02;
  robust.metrics.time_per_frame_ms = 20;
  return {fast, robust};
}

TEST(Runtime, SwitchesUpOnHardMotionAndDownWhenCalmAtFrameBoundaries) {
  RuntimeOptions o = offline_options();
  o.switching = true;
  o.switcher.statistic = policies::DivergenceStatistic::kRaw;
  o.switcher.min_dwell_s = 0.2;
  o.switcher.down_dwell_s = 0.5;
  o.gate.max_gap_s = 0.1;
  Harness h(o, {}, two_profiles());
  Frame f;
  int i = 0;
  auto push = [&](int count, bool hard) {
    for (int k = 0; k < count; ++k, ++i) {
      fill_frame(f, i, i / 30.0, 0.0, hard ? (i % 2) * 30 : 0);
      (void)h.runtime->push(std::move(f));
    }
  };
  push(30, false);
  push(30, true);
  push(60, false);
  const RunSummary s = h.runtime->stop();
  // Up once in the hard part, down once after the calm dwell.
  EXPECT_EQ(s.counters.profile_switches, 2u);
  std::vector<std::string> switches;
  for (const auto& e : h.recorder->events) {
    if (e.kind == EventKind::kProfileSwitch) switches.push_back(e.from_profile + ">" + e.to_profile);
  }
  ASSERT_EQ(switches.size(), 2u);
  EXPECT_EQ(switches[0], "fast>robust");
  EXPECT_EQ(switches[1], "robust>fast");
  // apply_params ran on the thread that runs process(), between two process() calls.
  std::lock_guard l(h.log->mutex);
  std::set<std::thread::id> threads(h.log->threads.begin(), h.log->threads.end());
  EXPECT_EQ(threads.size(), 1u);
  int applies = 0;
  for (const auto& c : h.log->calls) applies += c.rfind("apply:", 0) == 0;
  EXPECT_EQ(applies, 2);
  EXPECT_EQ(s.frames_per_profile.size(), 2u);
  EXPECT_GT(s.frames_per_profile[1], 0u);
}

TEST(Runtime, CommandsAreValidatedAnsweredAndApplied) {
  RuntimeOptions o = offline_options();
  Harness h(o, {}, two_profiles());
  Command bad;
  bad.kind = CommandKind::kForceProfile;
  bad.profile = "turbo";
  bad.id = 7;
  EXPECT_FALSE(h.runtime->submit(bad).accepted);
  Command force = bad;
  force.profile = "robust";
  force.id = 8;
  EXPECT_TRUE(h.runtime->submit(force).accepted);
  Command pause;
  pause.kind = CommandKind::kPauseGating;
  EXPECT_TRUE(h.runtime->submit(pause).accepted);
  Frame f;
  for (int i = 0; i < 20; ++i) {
    fill_frame(f, i, i / 30.0, 0.0);
    (void)h.runtime->push(std::move(f));
  }
  const RunSummary s = h.runtime->stop();
  EXPECT_EQ(s.counters.kept_by_gate, 20u);  // paused: every frame kept
  EXPECT_EQ(s.final_profile, "robust");
  bool rejected_7 = false, accepted_8 = false;
  for (const auto& e : h.recorder->events) {
    if (e.kind == EventKind::kCommandRejected && e.command_id == 7) {
      rejected_7 = e.reason.find("turbo") != std::string::npos;
    }
    if (e.kind == EventKind::kCommandAccepted && e.command_id == 8) accepted_8 = true;
  }
  EXPECT_TRUE(rejected_7);
  EXPECT_TRUE(accepted_8);
  for (const auto& p : h.recorder->poses) EXPECT_EQ(p.profile.view(), "robust");
}

TEST(Runtime, CommandsCanBeRefusedByConfiguration) {
  RuntimeOptions o = offline_options();
  o.accept_commands = false;
  Harness h(o);
  Command pause;
  pause.kind = CommandKind::kPauseGating;
  const CommandResult r = h.runtime->submit(pause);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("disabled"), std::string::npos);
  (void)h.runtime->stop();
}

TEST(Runtime, LowerChargeKeepsFewerFrames) {
  auto kept_at = [](double soc) {
    RuntimeOptions o = offline_options();
    Harness h(o, {}, {}, make_fixed_battery(soc));
    Frame f;
    for (int i = 0; i < 120; ++i) {
      fill_frame(f, i, i / 30.0, 0.004 * i);
      (void)h.runtime->push(std::move(f));
    }
    return h.runtime->stop().counters.kept_by_gate;
  };
  const auto full = kept_at(1.0);
  const auto low = kept_at(0.1);
  EXPECT_GT(full, low);
  EXPECT_GE(low, 1u);
}

TEST(Runtime, SimulatedBatteryIsDrainedByProcessedFrames) {
  policies::SimulatedBatteryOptions b;
  b.capacity_j = 10.0;
  b.idle_power_w = 0.0;
  b.processing_power_w = 100.0;
  RuntimeOptions o = offline_options();
  o.gate.mode = policies::GateMode::kEveryFrame;
  o.energy_model = b;
  Harness h(o, {}, two_profiles(), make_simulated_battery(b));
  Frame f;
  for (int i = 0; i < 10; ++i) {
    fill_frame(f, i, i / 30.0, 0.0);
    (void)h.runtime->push(std::move(f));
  }
  const RunSummary s = h.runtime->stop();
  // 10 frames of the "fast" profile: 5 ms at 100 W = 0.5 J each.
  EXPECT_NEAR(s.frame_energy_j, 5.0, 1e-9);
  EXPECT_LT(s.final_state_of_charge, 1.0);
}

TEST(Runtime, StopIsIdempotentAndRefusesLaterFrames) {
  Harness h(offline_options());
  const RunSummary a = h.runtime->stop();
  const RunSummary b = h.runtime->stop();
  EXPECT_EQ(a.counters.frames_in, b.counters.frames_in);
  Frame f;
  fill_frame(f, 0, 0.0, 0.0);
  EXPECT_EQ(h.runtime->push(std::move(f)), PushResult::kRefused);
}

TEST(Runtime, RejectsBadOptionsAndUnknownProfileParameters) {
  RuntimeOptions o;
  o.slam_queue_capacity = 0;
  o.gate.kappa = 2.0;
  auto log = std::make_shared<PipelineLog>();
  try {
    Runtime r(o, std::make_unique<ScriptedPipeline>(PipelineScript{}, log), {});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("slam_queue_capacity"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("kappa"), std::string::npos) << e.what();
  }
  profiles::Profile p;
  p.name = "bad";
  p.params["iterations"] = std::int64_t{3};
  const RuntimeOptions defaults;  // named: gcc 12 misreads a temporary's std::function as unset
  EXPECT_THROW(Runtime(defaults, std::make_unique<ScriptedPipeline>(PipelineScript{}, log), {p}),
               slam::ParamError);
}

}  // namespace
}  // namespace slamadapt::runtime
