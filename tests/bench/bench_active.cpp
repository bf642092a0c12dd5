// Cost of one active-SLAM planning step (Algorithm 1) at the active-sim defaults: camera 320x240,
// predictions 160x120 (--pred-downscale 2), kinfu's default 256^3 TSDF, the map after 20 frames of
// the synthetic handheld scene, and kinfu restricted to one worker thread (`threads 1`), so that
// the figures are one core's. Three planners in the same run, for the ratios:
//  - raycast/kl: today's first planner: 1 + 49 raycasts, 50 signatures, the histogram cost;
//  - warp/kl: one raycast warped to the 49 candidates, 49 signatures, the histogram cost;
//  - warp/flow: one raycast, the expected-flow cost (no candidate signature; the warp only for
//    the valid fraction).
// SLAM's own process() per frame is timed in the same run.
//
//   build/<dir>/tests/bench_active
// Counters: raycasts per plan. See docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <memory>

#include "slamadapt/policies/motion_planner.hpp"
#include "slamadapt/runtime/lab/active_predict.hpp"
#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/slam/factory.hpp"

namespace {

namespace rt = slamadapt::runtime;
namespace pol = slamadapt::policies;
namespace slam = slamadapt::slam;

struct World {
  rt::SyntheticScene scene = rt::SyntheticScene::generate(rt::SyntheticPreset::kHandheld, 1);
  rt::SyntheticTrajectory trajectory{rt::SyntheticPreset::kHandheld, 1};
  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline("kinfu");
  slamadapt::Frame frame;
  Eigen::Isometry3d T_est = Eigen::Isometry3d::Identity();
  rt::RenderOptions ro;

  World() {
    ro.colour = false;
    ro.noise = true;
    pipeline->start({{"threads", std::int64_t{1}}}, trajectory.T_world_cam(0.0));
    for (int i = 0; i < 20; ++i) step(i);
  }
  double step(int i) {
    ro.noise_seed = std::uint64_t(i);
    scene.render(trajectory.T_world_cam(i / 30.0), slamadapt::Intrinsics{}.scaled(0.5), frame, ro);
    frame.t_s = i / 30.0;
    const slam::TrackResult r = pipeline->process(frame);
    T_est = r.T_world_cam;
    return r.timings.total_ms;
  }
};

World& world() {
  static World w;
  return w;
}

/// range(0): 0 = raycast/kl, 1 = warp/kl, 2 = warp/flow.
void BM_PlanOneStep(benchmark::State& state) {
  World& w = world();
  rt::CandidatePredictorOptions cpo;  // 160x120, the active-sim default
  cpo.method =
      state.range(0) == 0 ? rt::PredictionMethod::kRaycastEach : rt::PredictionMethod::kWarp;
  pol::PlannerOptions po;
  po.cost_measure = state.range(0) == 2 ? pol::PlanCost::kFlow : pol::PlanCost::kHistogramKl;
  const bool histogram = po.cost_measure == pol::PlanCost::kHistogramKl;
  rt::CandidatePredictor predictor(*w.pipeline, cpo);
  const pol::MotionPlanner planner(po);
  int chosen = 0;
  for (auto _ : state) {
    predictor.begin(w.T_est, w.frame);
    const auto poses = pol::candidate_poses(w.T_est, po.steps);
    const pol::PlanResult plan =
        planner.plan(w.T_est, poses, [&](int, const Eigen::Isometry3d& pose) {
          return predictor.predict(pose, histogram);
        });
    chosen = plan.index;
    benchmark::DoNotOptimize(chosen);
  }
  state.counters["raycasts_per_plan"] =
      benchmark::Counter(double(predictor.raycasts()) / double(state.iterations()));
  state.counters["chosen"] = chosen;
  state.SetLabel(state.range(0) == 0   ? "raycast/kl"
                 : state.range(0) == 1 ? "warp/kl"
                                       : "warp/flow");
}
BENCHMARK(BM_PlanOneStep)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_SlamProcessFrame(benchmark::State& state) {
  World& w = world();
  int i = 20;
  for (auto _ : state) benchmark::DoNotOptimize(w.step(i++));
}
BENCHMARK(BM_SlamProcessFrame)
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
