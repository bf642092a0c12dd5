// Set-up cost of big profile files (issue 15: 4k profiles took 32 s to start, 63k hung):
//  - BM_ParseProfiles/N: parse and validate a file of N kinfu profiles (every parameter checked
//    against the pipeline, the pairwise Pareto check).
//  - BM_RuntimeSetUp/N: build a Runtime with N profiles (parameters merged with the defaults, the
//    n x n switch-cost matrix, the switcher); the pipeline is not started.
// N up to profiles::kMaxProfiles (1024); beyond it loading fails at once (profile_file_test).
// Run: build/<dir>/tests/bench_profiles  (docs/BENCHMARKS.md, "Profile files")
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/slam/factory.hpp"

namespace {

using namespace slamadapt;

/// N profiles that differ in a live, a resample and a reinit-class parameter, on a front
/// (ATE falls as energy rises) so that no dominance warning is issued.
profiles::ProfileFile make_front(std::size_t n) {
  profiles::ProfileFile f;
  f.pipeline = "kinfu";
  f.provenance = {"bench", "generated", "2026-12-17", "bench_profiles", ""};
  f.divergence.intensity = "intensity_kl";
  f.divergence.depth = "depth_kl";
  f.divergence.statistic = "max";
  f.objectives = {"ate_m", "energy_j_per_frame"};
  for (std::size_t i = 0; i < n; ++i) {
    profiles::Profile p;
    p.name = "p";
    p.name.append(std::to_string(i));  // not "p" + ...: GCC 12 -Wrestrict false positive
    p.params["icp_iterations_l0"] = std::int64_t(1 + i % 20);
    p.params["compute_size_ratio"] = std::int64_t{1} << ((i / 20) % 4);  // 1, 2, 4, 8
    p.params["volume_resolution"] = std::int64_t(32 + 32 * ((i / 160) % 8));
    p.ms_bound = {1.0 + double(i) * 1e-3, 0.2 + double(i) * 1e-4};
    p.metrics.ate_m = 0.5 / (1.0 + double(i));
    p.metrics.energy_j_per_frame = 0.01 * (1.0 + double(i));
    p.metrics.time_per_frame_ms = 1.0 + double(i);
    f.profiles.push_back(std::move(p));
  }
  return f;
}

void BM_ParseProfiles(benchmark::State& state) {
  const auto pipeline = slam::make_pipeline("kinfu");
  const profiles::PipelineInfo info{pipeline->name(), pipeline->describe_params()};
  const std::string text = profiles::write_profile_text(make_front(std::size_t(state.range(0))));
  for (auto _ : state) {
    const profiles::LoadResult r = profiles::parse_profile_text(text, "bench.yaml", &info);
    if (!r.ok()) state.SkipWithError(r.report().c_str());
    benchmark::DoNotOptimize(r);
  }
  state.counters["file_mb"] = double(text.size()) / 1e6;
}
BENCHMARK(BM_ParseProfiles)->Arg(100)->Arg(1024)->Unit(benchmark::kMillisecond);

void BM_RuntimeSetUp(benchmark::State& state) {
  const auto front = make_front(std::size_t(state.range(0)));
  const runtime::RuntimeOptions options;
  for (auto _ : state) {
    runtime::Runtime rt(options, slam::make_pipeline("kinfu"), front.profiles);
    benchmark::DoNotOptimize(rt.profiles().size());
  }
}
BENCHMARK(BM_RuntimeSetUp)->Arg(100)->Arg(1024)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
