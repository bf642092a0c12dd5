// TrackResult::quality of the built-in pipeline on the analytic room (kinfu_scene.hpp): measured
// and in range on tracked frames, a low inlier fraction when tracking is lost, and NaN
// ("not measured") on frames that were not tracked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "kinfu_scene.hpp"
#include "slamadapt/slam/kinfu.hpp"

namespace slamadapt::slam {
namespace {

using test::BoxRoom;

constexpr int kWidth = 320;
constexpr int kHeight = 240;

/// Small volume and a room-sized cube so that the test stays fast (also under ASan).
ParamSet test_params() {
  return {{"volume_resolution", std::int64_t{128}}, {"volume_size", 6.0}, {"mu", 0.1}};
}

bool in_unit_range(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }

class KinfuQualityTest : public ::testing::Test {
 protected:
  Frame frame(int i) const {
    return room_.render(BoxRoom::path_pose(i), kWidth, kHeight, i / 30.0);
  }

  BoxRoom room_;
  KinfuPipeline kinfu_;
};

TEST_F(KinfuQualityTest, TrackedFramesReportFiniteQualityInRange) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  // The first frame creates the map: nothing to track against, so no tracking measurements; the
  // depth of the frame is measured all the same.
  const TrackResult first = kinfu_.process(frame(0));
  EXPECT_TRUE(std::isnan(first.quality.inlier_fraction));
  EXPECT_TRUE(std::isnan(first.quality.residual_m));
  EXPECT_TRUE(std::isnan(first.quality.model_coverage));
  EXPECT_TRUE(std::isnan(first.quality.pose_change_m));
  EXPECT_GT(first.quality.valid_depth_fraction, 0.9);  // the room fills the view
  EXPECT_LE(first.quality.valid_depth_fraction, 1.0);

  for (int i = 1; i < 15; ++i) {
    const TrackResult r = kinfu_.process(frame(i));
    ASSERT_EQ(r.status, TrackingStatus::kOk) << "frame " << i << ": " << r.note;
    const TrackingQuality& q = r.quality;
    EXPECT_TRUE(in_unit_range(q.inlier_fraction)) << q.inlier_fraction;
    EXPECT_TRUE(in_unit_range(q.model_coverage)) << q.model_coverage;
    EXPECT_TRUE(in_unit_range(q.valid_depth_fraction)) << q.valid_depth_fraction;
    // Exact synthetic depth: most valid pixels are inliers, the residual is well under a voxel.
    EXPECT_GT(q.inlier_fraction, 0.6) << "frame " << i;
    EXPECT_GT(q.model_coverage, 0.8) << "frame " << i;
    ASSERT_TRUE(std::isfinite(q.residual_m));
    EXPECT_GE(q.residual_m, 0.0);
    EXPECT_LT(q.residual_m, 0.02);
    // The pose change is the camera's motion between frames (the path moves a few mm a frame).
    ASSERT_TRUE(std::isfinite(q.pose_change_m));
    ASSERT_TRUE(std::isfinite(q.pose_change_deg));
    const double true_step_m =
        (BoxRoom::path_pose(i).translation() - BoxRoom::path_pose(i - 1).translation()).norm();
    EXPECT_NEAR(q.pose_change_m, true_step_m, 0.01) << "frame " << i;
    EXPECT_LT(q.pose_change_deg, 5.0);
    // The statistics agree with the pipeline's own counters.
    const KinfuStats stats = kinfu_.stats();
    EXPECT_EQ(q.inlier_fraction, stats.last_inlier_ratio);
    EXPECT_EQ(q.residual_m, stats.last_icp_rms_m);
    EXPECT_EQ(q.model_coverage, stats.last_model_coverage);
  }
}

TEST_F(KinfuQualityTest, LostFrameReportsALowInlierFraction) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  double tracked_inliers = 0.0;
  for (int i = 0; i < 10; ++i) tracked_inliers = kinfu_.process(frame(i)).quality.inlier_fraction;
  ASSERT_GT(tracked_inliers, 0.6);
  // A kidnap: near the far wall looking back, a view the model seen from the last pose does not
  // explain.
  Eigen::Isometry3d kidnapped = BoxRoom::path_pose(10);
  kidnapped.translation() = Eigen::Vector3d(0.2, 0.0, 3.2);
  kidnapped.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
  const TrackResult r = kinfu_.process(room_.render(kidnapped, kWidth, kHeight));
  ASSERT_EQ(r.status, TrackingStatus::kLost) << r.note;
  const TrackingQuality& q = r.quality;
  ASSERT_FALSE(std::isnan(q.inlier_fraction));
  EXPECT_TRUE(in_unit_range(q.inlier_fraction)) << q.inlier_fraction;
  EXPECT_LT(q.inlier_fraction, 0.1) << r.note;  // below the default lost_inlier_ratio
  EXPECT_LT(q.inlier_fraction, 0.2 * tracked_inliers);
  // The depth itself is there (part of the room lies beyond depth_cutoff): the loss is the
  // tracker's, not the sensor's.
  EXPECT_GT(q.valid_depth_fraction, 0.5);
}

TEST_F(KinfuQualityTest, FramesThatAreNotTrackedReportNaN) {
  ParamSet params = test_params();
  params["tracking_rate"] = std::int64_t{2};
  kinfu_.start(params, BoxRoom::path_pose(0));
  (void)kinfu_.process(frame(0));
  // tracking_rate 2: every second frame returns the last pose without tracking.
  const TrackResult skipped = kinfu_.process(frame(1));
  EXPECT_NE(skipped.note.find("not tracked"), std::string::npos) << skipped.note;
  EXPECT_TRUE(std::isnan(skipped.quality.inlier_fraction));
  EXPECT_TRUE(std::isnan(skipped.quality.residual_m));
  EXPECT_TRUE(std::isnan(skipped.quality.model_coverage));
  EXPECT_TRUE(std::isnan(skipped.quality.valid_depth_fraction));
  const TrackResult tracked = kinfu_.process(frame(2));
  EXPECT_TRUE(in_unit_range(tracked.quality.inlier_fraction)) << tracked.note;

  // A frame without valid depth is rejected before tracking: its depth fraction is measured (0),
  // the tracking measurements are not.
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  (void)kinfu_.process(frame(0));
  Frame no_depth = frame(1);
  std::fill(no_depth.depth_m.pixels.begin(), no_depth.depth_m.pixels.end(), 0.0f);
  const TrackResult rejected = kinfu_.process(no_depth);
  EXPECT_EQ(rejected.status, TrackingStatus::kLost);
  EXPECT_EQ(rejected.quality.valid_depth_fraction, 0.0);
  EXPECT_TRUE(std::isnan(rejected.quality.inlier_fraction));
  EXPECT_TRUE(std::isnan(rejected.quality.pose_change_m));

  // Not started: nothing measured.
  KinfuPipeline fresh;
  const TrackResult unstarted = fresh.process(frame(0));
  EXPECT_TRUE(std::isnan(unstarted.quality.inlier_fraction));
  EXPECT_TRUE(std::isnan(unstarted.quality.valid_depth_fraction));
}

}  // namespace
}  // namespace slamadapt::slam
