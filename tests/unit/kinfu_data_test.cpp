// The built-in pipeline on real frames: the first 60 frames of TUM fr1_rpy with the default
// profile. A loose bound that catches regressions; the full 240-frame accuracy and speed figures
// come from tests/bench/bench_kinfu.cpp (docs/BENCHMARKS.md).
#include <gtest/gtest.h>

#include "kinfu_run.hpp"
#include "slamadapt/slam/factory.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

TEST(KinfuData, DefaultProfileTracksTheFirstFramesOfFr1Rpy) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const auto frames =
      test::load_frames("tum:" + test::data_path("tum_fr1_rpy").string(), /*max_frames=*/60);
  ASSERT_EQ(frames.size(), 60u);
  auto pipeline = make_pipeline("kinfu");
  const test::SequenceRun run = test::run_sequence(*pipeline, {}, frames);
  ASSERT_EQ(run.ground_truth.size(), frames.size());
  // Measured 0.029-0.031 m on these frames (2 cores); 0.05 m leaves room for platform noise.
  EXPECT_LT(run.ate_rmse_m, 0.05);
  EXPECT_GE(run.ok + run.degraded, 50);
  // A constant pose would score far worse: the camera really moves here.
  test::SequenceRun still = run;
  for (auto& p : still.estimate) {
    p.t_world_cam = still.estimate.front().t_world_cam;
    p.q_world_cam = still.estimate.front().q_world_cam;
  }
  EXPECT_GT(compute_ate(still.ground_truth, still.estimate).translation_m.rmse, 2.0 * run.ate_rmse_m);
}

}  // namespace
}  // namespace slamadapt::slam
