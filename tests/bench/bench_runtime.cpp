// The runtime's own cost, without SLAM (a pipeline that returns at once):
//  - BM_RuntimeGateWork: divergence + battery + gate + switcher + notices per frame on 640x480
//    TUM fr1_rpy frames pushed through a running Runtime; counters gate_p50_ms / gate_p99_ms are the
//    runtime's own measurement of its work per frame (RunSummary::gate_work_ms), decision latency
//    p99 is push-to-decision. Budget: p99 <= 2 ms at 640x480 (docs/BENCHMARKS.md, "Runtime").
//  - BM_RuntimeMemoryFlat: a long synthetic stream (SLAMADAPT_BENCH_FRAMES frames, default 5400 =
//    3 minutes at 30 Hz; 18000 = the 10 minutes) through the runtime; counters are the resident set size after the first
//    10 % of the frames and at the end (MB), and the growth between them.
// Run: build/<dir>/tests/bench_runtime  (data from SLAMADAPT_DATA_DIR or ../shared/data)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "runtime_test_fakes.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/metrics.hpp"

namespace {

namespace rt = slamadapt::runtime;
namespace slam = slamadapt::slam;

std::string data_dir() {
  if (const char* env = std::getenv("SLAMADAPT_DATA_DIR"); env && *env) return env;
  return SLAMADAPT_DEFAULT_DATA_DIR;
}

// Arg 0: frames; arg 1: which gate, at 1/3 where it has a budget: 0 = the paper's divergence gate,
// 1 = the default budget gate (`budget` = budget:align@path), 2 = the budget gate on all four motion
// measures (threshold rule), 3 = budget:photometric (threshold rule, the default before the path
// rule), 4 = the throttle fixed:3 (the reference: signatures and the log, no measure compared).
void BM_RuntimeGateWork(benchmark::State& state) {
  const std::string tum = data_dir() + "/tum_fr1_rpy";
  if (!std::filesystem::exists(tum)) {
    state.SkipWithError(("no data at " + tum).c_str());
    return;
  }
  rt::SourceOptions so;
  so.load_colour = false;
  so.max_frames = 60;  // 60 real frames in memory (~90 MB), replayed in a loop
  auto source = rt::open_source("tum:" + tum, so);
  std::vector<slamadapt::Frame> frames;
  slamadapt::Frame f;
  while (source->next(f).status == rt::PullStatus::kFrame) frames.push_back(f);

  rt::RunSummary summary;
  for (auto _ : state) {
    rt::RuntimeOptions o;
    o.block_when_full = true;
    if (state.range(1) == 1) rt::apply_gate_spec("budget", o);
    if (state.range(1) == 2) rt::apply_gate_spec("budget:photometric+geometric+flow+align", o);
    if (state.range(1) == 3) rt::apply_gate_spec("budget:photometric", o);
    if (state.range(1) == 4) rt::apply_gate_spec("fixed:3", o);
    o.gate.budget.keep_fraction = 1.0 / 3.0;
    rt::Runtime runtime(o, std::make_unique<slamadapt::test::QuietPipeline>(), {}, rt::make_fixed_battery(0.7));
    runtime.start();
    slamadapt::Frame push_frame;
    const int n = int(state.range(0));
    for (int i = 0; i < n; ++i) {
      const slamadapt::Frame& src = frames[std::size_t(i) % frames.size()];
      push_frame.t_s = i / 30.0;
      push_frame.index = i;
      push_frame.intrinsics = src.intrinsics;
      push_frame.intensity.resize(src.width(), src.height());
      push_frame.depth_m.resize(src.width(), src.height());
      std::copy(src.intensity.pixels.begin(), src.intensity.pixels.end(),
                push_frame.intensity.pixels.begin());
      std::copy(src.depth_m.pixels.begin(), src.depth_m.pixels.end(),
                push_frame.depth_m.pixels.begin());
      push_frame.T_world_cam_gt = src.T_world_cam_gt;
      (void)runtime.push(std::move(push_frame));
    }
    summary = runtime.stop();
  }
  state.counters["frames"] = double(summary.gate_work_ms.count);
  state.counters["gate_mean_ms"] = summary.gate_work_ms.mean_ms;
  state.counters["gate_p50_ms"] = summary.gate_work_ms.p50_ms;
  state.counters["gate_p99_ms"] = summary.gate_work_ms.p99_ms;
  state.counters["gate_max_ms"] = summary.gate_work_ms.max_ms;
  state.counters["decision_latency_p99_ms"] = summary.decision_latency_ms.p99_ms;
  state.counters["kept"] = double(summary.counters.kept_by_gate);
}
BENCHMARK(BM_RuntimeGateWork)
    ->Args({600, 0})
    ->Args({600, 1})
    ->Args({600, 2})
    ->Args({600, 3})
    ->Args({600, 4})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

struct RssSampler final : rt::RuntimeObserver {
  std::int64_t every = 500;
  std::int64_t at_warmup = 0;
  std::int64_t warmup_index = 0;
  std::int64_t last = 0, peak = 0;
  void on_pose(const rt::FramePose& p) override {
    if (p.index % every != 0) return;
    const std::int64_t rss = slam::current_memory_bytes();
    if (p.index >= warmup_index && at_warmup == 0) at_warmup = rss;
    last = rss;
    peak = std::max(peak, rss);
  }
};

void BM_RuntimeMemoryFlat(benchmark::State& state) {
  std::int64_t frames = 5400;
  if (const char* env = std::getenv("SLAMADAPT_BENCH_FRAMES"); env && *env) frames = std::atoll(env);
  for (auto _ : state) {
    rt::SourceOptions so;
    so.load_colour = false;
    so.max_frames = frames;
    auto source =
        rt::open_source("synthetic:alternating?seed=1&frames=" + std::to_string(frames), so);
    rt::RuntimeOptions o;
    o.block_when_full = true;
    o.gate.mode = slamadapt::policies::GateMode::kEveryFrame;  // every frame through every thread
    auto sampler = std::make_shared<RssSampler>();
    sampler->warmup_index = frames / 10;
    rt::Runtime runtime(o, std::make_unique<slamadapt::test::QuietPipeline>(), {}, rt::make_fixed_battery(1.0));
    runtime.add_observer(sampler);
    const rt::RunSummary s = runtime.run_source(*source);
    state.counters["frames"] = double(s.counters.frames_in);
    state.counters["stream_s"] = s.stream_duration_s;
    state.counters["rss_after_10pct_mb"] = double(sampler->at_warmup) / 1e6;
    state.counters["rss_end_mb"] = double(sampler->last) / 1e6;
    state.counters["rss_peak_mb"] = double(sampler->peak) / 1e6;
    state.counters["growth_mb"] = double(sampler->last - sampler->at_warmup) / 1e6;
    state.counters["gate_p99_ms"] = s.gate_work_ms.p99_ms;
  }
}
BENCHMARK(BM_RuntimeMemoryFlat)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
