// DDS benchmarks on loopback (domains 60..61; see docs/BENCHMARKS.md, section DDS).
//
// BM_StatePublishToReceipt: the bridge's post_state in this process to the sample's arrival in a
// second process (this executable re-executed as a subscriber), on loopback with the tests'
// configuration. Latency = receipt wall clock - RuntimeState::wall_ns set just before post_state
// (one host, one clock). Reported as p50/p99/max in microseconds over `kSamples` states at 500 Hz.
//
// BM_FramePathCost/{0,1}: what the runtime's frame path pays per frame for DDS: one post_decision
// and one post_state, with the bridge (1) vs without (0, the same struct copies into a local).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "../integration/dds_test_util.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"

namespace {

using namespace slamadapt::runtime;
using namespace std::chrono_literals;

constexpr int kSamples = 2000;

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
}

int receiver_role() {
  DdsMonitorOptions mo;
  mo.dds = slamadapt::test::loopback_options(slamadapt::test::env_int("DDS_DOMAIN", 0));
  mo.events = false;
  DdsMonitor monitor(mo);
  std::vector<double> latency_us;
  latency_us.reserve(kSamples);
  bool last_seen = false;
  monitor.on_state([&](const RuntimeState& s) {
    const std::int64_t now = wall_now_ns();
    if (s.counters.frames_in == 0) return;  // the warm-up state
    last_seen = last_seen || s.counters.frames_in == std::uint64_t(kSamples);
    latency_us.push_back(double(now - s.wall_ns) * 1e-3);
  });
  std::printf("{\"ready\": true}\n");
  std::fflush(stdout);
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  // State is a latest-value topic (keep-last 1): a state can be overwritten by the next one
  // before it is taken, so wait for the last one rather than for all of them.
  while (!last_seen && std::chrono::steady_clock::now() < deadline) monitor.poll(5ms);
  const nlohmann::json j = {{"n", latency_us.size()},
                            {"p50_us", quantile(latency_us, 0.5)},
                            {"p99_us", quantile(latency_us, 0.99)},
                            {"max_us", quantile(latency_us, 1.0)}};
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"receiver", &receiver_role}});

void BM_StatePublishToReceipt(benchmark::State& state) {
  for (auto _ : state) {
    DdsBridgeOptions bo;
    bo.dds = slamadapt::test::loopback_options(60);
    bo.battery = BatteryInput::kNone;
    DdsBridge bridge(bo);
    slamadapt::test::ChildProcess child("receiver", {{"DDS_DOMAIN", "60"}});
    child.next_line(10s);
    RuntimeState s;
    s.active_profile = "fast";
    bridge.post_state(s);  // warm-up; frames_in 0 is ignored by the receiver
    if (!bridge.wait_for_state_readers(1, 10s)) {
      state.SkipWithError("no subscriber matched");
      return;
    }
    std::this_thread::sleep_for(200ms);
    for (int i = 1; i <= kSamples; ++i) {
      s.counters.frames_in = std::uint64_t(i);
      s.wall_ns = wall_now_ns();
      bridge.post_state(s);
      std::this_thread::sleep_for(2ms);  // 500 Hz: every state is published, none coalesced
    }
    const auto r = nlohmann::json::parse(child.next_line(30s), nullptr, false);
    if (!r.is_object() || r.value("n", 0) == 0) {
      state.SkipWithError("receiver got nothing");
      return;
    }
    state.counters["received"] = r["n"].get<double>();
    state.counters["p50_us"] = r["p50_us"].get<double>();
    state.counters["p99_us"] = r["p99_us"].get<double>();
    state.counters["max_us"] = r["max_us"].get<double>();
  }
}
BENCHMARK(BM_StatePublishToReceipt)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FramePathCost(benchmark::State& state) {
  const bool with_dds = state.range(0) != 0;
  std::unique_ptr<DdsBridge> bridge;
  if (with_dds) {
    DdsBridgeOptions bo;
    bo.dds = slamadapt::test::loopback_options(61);
    bo.battery = BatteryInput::kNone;
    bridge = std::make_unique<DdsBridge>(bo);
  }
  RuntimeState s;
  s.active_profile = "fast";
  FrameDecision d;
  d.active_profile = "fast";
  RuntimeState sink_state;
  FrameDecision sink_decision;
  std::uint64_t n = 0;
  for (auto _ : state) {
    d.index = std::int64_t(++n);
    s.counters.frames_in = n;
    if (bridge) {
      bridge->post_decision(d);
      bridge->post_state(s);
    } else {
      sink_decision = d;
      sink_state = s;
      benchmark::DoNotOptimize(sink_decision);
      benchmark::DoNotOptimize(sink_state);
    }
  }
  if (bridge) {
    const DdsBridgeStats st = bridge->stats();
    state.counters["decisions_dropped"] = double(st.decisions_dropped);
  }
}
BENCHMARK(BM_FramePathCost)->Arg(0)->Arg(1)->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
