// The built-in pipeline on real frames: the first frames of TUM fr1_rpy with the default
// profile. A loose bound that catches regressions; the full 240-frame accuracy and speed figures
// come from tests/bench/bench_kinfu.cpp (docs/BENCHMARKS.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "kinfu_run.hpp"
#include "slamadapt/slam/factory.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

// The first 120 frames: they include the camera's ~96 degree yaw around frames 40-50, which turns
// the scene out of the volume where it was first placed (the volume must follow the camera).
constexpr int kFrames = 120;

TEST(KinfuData, DefaultProfileTracksTheFirstFramesOfFr1Rpy) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const auto frames =
      test::load_frames("tum:" + test::data_path("tum_fr1_rpy").string(), kFrames);
  ASSERT_EQ(frames.size(), std::size_t(kFrames));
  auto pipeline = make_pipeline("kinfu");
  const test::SequenceRun run = test::run_sequence(*pipeline, {}, frames);
  ASSERT_EQ(run.ground_truth.size(), frames.size());
  // Measured 0.0246 m on these frames (all tracked, 2026-12-13); the bound for the whole
  // 240 frames is 0.03 m, and 0.035 m leaves room for run-to-run noise (TBB reduction order).
  EXPECT_LT(run.ate_rmse_m, 0.035);
  std::printf("kinfu default, first %d fr1_rpy frames: ATE RMSE %.4f m, %d ok, %d degraded\n",
              kFrames, run.ate_rmse_m, run.ok, run.degraded);
  EXPECT_GE(run.ok + run.degraded, kFrames - 3);
  // The camera mostly rotates in place here, so a constant pose scores well on translation alone;
  // what tracking must get right is the rotation. Compare the rotation from the first to the last
  // frame, estimated vs true (a constant pose would be off by all of it).
  const auto rotation_deg = [](const slam::Trajectory& t) {
    const Eigen::Quaterniond a = t.front().q_world_cam.normalized();
    const Eigen::Quaterniond b = t.back().q_world_cam.normalized();
    return Eigen::AngleAxisd(a.inverse() * b).angle() * 180.0 / M_PI;
  };
  const double true_deg = rotation_deg(run.ground_truth);
  const double est_deg = rotation_deg(run.estimate);
  ASSERT_GT(true_deg, 10.0) << "these frames should rotate the camera";
  EXPECT_NEAR(est_deg, true_deg, 0.15 * true_deg);
}

}  // namespace
}  // namespace slamadapt::slam
