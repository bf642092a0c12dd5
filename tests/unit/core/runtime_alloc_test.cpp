// The runtime's steady state allocates nothing: push(), the gate thread (divergence, battery, gate,
// switcher, notices), the SLAM thread around Pipeline::process, and the notifier thread. This binary
// replaces the global operator new (tests/support/alloc_counter.hpp) and counts every allocation of
// every thread during a window of 200 frames of 640x480 after a warm-up (the frame pool and the
// signatures are sized by then), for each kind of gate.
#include <gtest/gtest.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <string>
#include <thread>

#include "alloc_counter.hpp"
#include "runtime_test_fakes.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"

using slamadapt::test::g_allocations;
using slamadapt::test::g_counting;

namespace slamadapt::runtime {
namespace {

struct CountingObserver final : RuntimeObserver {
  std::atomic<long> decisions{0}, poses{0};
  void on_decision(const FrameDecision&) override { decisions.fetch_add(1); }
  void on_pose(const FramePose&) override { poses.fetch_add(1); }
};

class RuntimeAllocation : public ::testing::TestWithParam<const char*> {};

// For the paper's divergence gate (the run's default) and the budget gate (its default,
// budget:align@path, and the threshold rule on the photometric residual).
TEST_P(RuntimeAllocation, SteadyStateAllocatesNothingOnAnyThread) {
  RuntimeOptions o;
  apply_gate_spec(GetParam(), o);
  o.gate.budget.keep_fraction = 1.0 / 3.0;
  o.block_when_full = true;  // deterministic: no frame is lost while counting
  profiles::Profile a, b;
  a.name = "fast";
  a.ms_bound = {50.0, 50.0};  // never exceeded: the switcher runs but never switches (no events)
  a.metrics.time_per_frame_ms = 5;
  b.name = "robust";
  b.ms_bound = {100.0, 100.0};
  b.metrics.time_per_frame_ms = 10;
  policies::SimulatedBatteryOptions battery;
  o.energy_model = battery;
  Runtime rt(o, std::make_unique<test::QuietPipeline>(), {a, b}, make_simulated_battery(battery));
  auto observer = std::make_shared<CountingObserver>();
  rt.add_observer(observer);
  rt.start();

  Frame f;
  auto push = [&](int i) {
    // Slow drift plus a brightness step every 10 frames: some frames kept, most dropped.
    test::fill_frame(f, i, i / 30.0, 0.002 * (i % 200), (i % 10 == 0) ? 6 : 0, 640, 480);
    ASSERT_NE(rt.push(std::move(f)), PushResult::kRefused);
  };
  for (int i = 0; i < 60; ++i) push(i);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  // The counter sees allocations (so a zero below means something).
  g_allocations = 0;
  g_counting = true;
  int* volatile probe = new int(1);  // volatile: the new/delete pair cannot be elided
  delete probe;
  g_counting = false;
  ASSERT_EQ(g_allocations.load(), 1);

  g_allocations = 0;
  g_counting = true;
  for (int i = 60; i < 260; ++i) push(i);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let every thread finish the window
  g_counting = false;
  const long allocations = g_allocations.load();

  const RunSummary s = rt.stop();
  EXPECT_EQ(allocations, 0) << "heap allocations during 200 steady-state frames";
  EXPECT_EQ(s.counters.frames_in, 260u);
  EXPECT_GT(s.counters.kept_by_gate, 20u);            // the window had kept frames...
  EXPECT_GT(s.counters.dropped_below_threshold, 20u);  // ...and dropped ones
  EXPECT_EQ(observer->decisions.load(), 260);
}

INSTANTIATE_TEST_SUITE_P(Gates, RuntimeAllocation,
                         ::testing::Values("divergence", "budget", "budget:photometric"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           std::string name = p.param;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace slamadapt::runtime
