// Cost of one active-SLAM planning step (Algorithm 1): 49 renders of the map at the candidate
// poses, their divergence signatures against the reference, and the choice; at 320x240 (the camera
// size) and at 160x120 (the active-sim default, --pred-downscale 2). The map is the built-in
// pipeline's after 20 frames of the synthetic handheld scene at 320x240; SLAM's own process() per
// frame is timed in the same run for the ratio.
//
//   build/<dir>/tests/bench_active
// Counters: ms_per_plan (= time per iteration), renders (49 per plan). See docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <memory>

#include "slamadapt/policies/motion_planner.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"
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
    pipeline->start({}, trajectory.T_world_cam(0.0));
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

void BM_PlanOneStep(benchmark::State& state) {
  World& w = world();
  const int width = int(state.range(0));
  const int height = width * 3 / 4;
  const slamadapt::Intrinsics k = slamadapt::Intrinsics{}.scaled(width / 640.0);
  const rt::DivergenceEngine engine;
  rt::FrameSignature ref_sig, cand_sig;
  slamadapt::IntensityImage ref_i(width, height), pred_i(width, height);
  slamadapt::DepthImage ref_d(width, height), pred_d(width, height);
  const pol::PlannerOptions po;
  const pol::MotionPlanner planner(po);
  int chosen = 0;
  for (auto _ : state) {
    (void)w.pipeline->render(w.T_est, k, ref_i, ref_d);
    (void)engine.compute_signature(ref_i, ref_d, k, 0.0, ref_sig);
    const auto poses = pol::candidate_poses(w.T_est, po.steps);
    const pol::PlanResult plan =
        planner.plan(w.T_est, poses, [&](int, const Eigen::Isometry3d& pose) {
          pol::CandidatePrediction p;
          p.valid_fraction = w.pipeline->render(pose, k, pred_i, pred_d);
          (void)engine.compute_signature(pred_i, pred_d, k, 0.0, cand_sig);
          const rt::Divergence d = engine.divergence(cand_sig, ref_sig);
          p.ok = d.ok();
          p.delta_intensity = d.intensity;
          p.delta_depth = d.depth;
          p.depth_valid = d.depth_valid;
          return p;
        });
    chosen = plan.index;
    benchmark::DoNotOptimize(chosen);
  }
  state.counters["renders_per_plan"] = 1 + pol::kCandidateCount;
  state.counters["chosen"] = chosen;
}
BENCHMARK(BM_PlanOneStep)->Arg(320)->Arg(160)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SlamProcessFrame(benchmark::State& state) {
  World& w = world();
  int i = 20;
  for (auto _ : state) benchmark::DoNotOptimize(w.step(i++));
}
BENCHMARK(BM_SlamProcessFrame)->Iterations(30)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
