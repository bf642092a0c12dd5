// The OpenCV RGB-D odometry plugin, loaded through the plugin ABI, on the first real frames of TUM
// fr1_rpy: it must track, and its ATE against the motion-capture ground truth must be reported.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/plugin.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

TEST(OpenCvPluginOnTum, TracksTheFirstFramesOfFr1RpyAndReportsAte) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const auto pipeline = PluginPipeline::load(SLAMADAPT_OPENCV_RGBD_PLUGIN);
  runtime::SourceOptions source_options;
  source_options.load_colour = false;
  source_options.max_frames = 30;
  const auto source =
      runtime::open_source("tum:" + test::data_path("tum_fr1_rpy").string(), source_options);

  Trajectory gt;
  Trajectory est;
  slamadapt::Frame frame;
  int tracked = 0;
  int frames = 0;
  std::vector<double> times_ms;
  while (true) {
    const runtime::PullResult pull = source->next(frame);
    if (pull.status == runtime::PullStatus::kEnd) break;
    ASSERT_NE(pull.status, runtime::PullStatus::kFailed) << pull.reason;
    if (pull.status != runtime::PullStatus::kFrame) continue;
    ASSERT_TRUE(frame.T_world_cam_gt.has_value()) << "frame " << frame.index << " has no ground truth";
    if (frames == 0) pipeline->start({}, *frame.T_world_cam_gt);
    const TrackResult r = pipeline->process(frame);
    ++frames;
    tracked += r.status == TrackingStatus::kOk ? 1 : 0;
    times_ms.push_back(r.timings.total_ms);
    gt.push_back(StampedPose::from_isometry(frame.t_s, *frame.T_world_cam_gt));
    est.push_back(StampedPose::from_isometry(frame.t_s, r.T_world_cam));
  }
  ASSERT_EQ(frames, 30);
  EXPECT_GE(tracked, 27) << "OpenCV odometry lost track on more than 3 of 30 frames";
  const AteResult ate = compute_ate(gt, est);
  EXPECT_EQ(ate.translation_m.count, 30u);
  // Frame-to-frame odometry drifts, but over 1 s of fr1_rpy it stays within a few centimetres.
  EXPECT_LT(ate.translation_m.rmse, 0.05);
  const FrameTimeStats t = frame_time_stats(times_ms);
  std::printf("opencv-rgbd-odometry on fr1_rpy[0:30]: ATE rmse %.4f m, tracked %d/30, %.1f ms/frame\n",
              ate.translation_m.rmse, tracked, t.mean_ms);
}

}  // namespace
}  // namespace slamadapt::slam
