// Synthetic renderer throughput: frames per second per preset and size, noise on and off, and the
// TUM source's read rate on the real fr1_rpy frames for comparison. See docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/synthetic.hpp"

namespace {

using namespace slamadapt;  // frame types
using namespace slamadapt::runtime;

// args: preset, width, noise, parallel
void BM_SyntheticRender(benchmark::State& state) {
  const auto preset = static_cast<SyntheticPreset>(state.range(0));
  const SyntheticScene scene = SyntheticScene::generate(preset, 1);
  const SyntheticTrajectory trajectory(preset, 1);
  RenderOptions options;
  options.width = int(state.range(1));
  options.height = options.width * 3 / 4;
  options.noise = state.range(2) != 0;
  options.parallel = state.range(3) != 0;
  const Intrinsics K = Intrinsics{}.scaled(options.width / 640.0);
  Frame frame;
  std::int64_t k = 0;
  for (auto _ : state) {
    options.noise_seed = std::uint64_t(k);
    scene.render(trajectory.T_world_cam(double(k) / 30.0), K, frame, options);
    benchmark::DoNotOptimize(frame.depth_m.pixels.data());
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(to_string(preset)) + (options.noise ? " noise" : " exact") +
                 (options.parallel ? " tbb" : " 1-thread"));
}
BENCHMARK(BM_SyntheticRender)
    ->ArgNames({"preset", "width", "noise", "parallel"})
    ->Args({0, 320, 1, 1})
    ->Args({1, 320, 1, 1})
    ->Args({2, 320, 1, 1})
    ->Args({3, 320, 1, 1})
    ->Args({0, 320, 0, 1})
    ->Args({0, 320, 1, 0})
    ->Args({1, 320, 1, 0})
    ->Args({0, 640, 1, 1})
    ->Args({1, 640, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The whole source path (trajectory + render + frame bookkeeping) at the default settings.
void BM_SyntheticSourceDefault(benchmark::State& state) {
  auto source = open_source(std::string(kDefaultSourceUri) + "?frames=1000000");
  Frame frame;
  for (auto _ : state) {
    if (source->next(frame).status != PullStatus::kFrame) state.SkipWithError("source ended");
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SyntheticSourceDefault)->Unit(benchmark::kMillisecond)->UseRealTime();

// Reading and decoding the real 640x480 TUM frames (two PNGs per frame), for comparison.
void BM_TumSourceRead(benchmark::State& state) {
  const char* env = std::getenv("SLAMADAPT_DATA_DIR");
  const std::filesystem::path folder =
      std::filesystem::path(env && *env ? env : SLAMADAPT_DEFAULT_DATA_DIR) / "tum_fr1_rpy";
  if (!std::filesystem::exists(folder)) {
    state.SkipWithError("tum_fr1_rpy missing (set SLAMADAPT_DATA_DIR)");
    return;
  }
  auto source = open_source("tum:" + folder.string());
  Frame frame;
  for (auto _ : state) {
    PullResult r = source->next(frame);
    if (r.status == PullStatus::kEnd) {
      state.PauseTiming();
      source = open_source("tum:" + folder.string());
      state.ResumeTiming();
      r = source->next(frame);
    }
    benchmark::DoNotOptimize(frame.depth_m.pixels.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TumSourceRead)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
