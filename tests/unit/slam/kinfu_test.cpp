// The built-in pipeline on an analytic scene (tests/support/kinfu_scene.hpp): tracking, live and
// resampling parameter changes, bad input, loss and recovery, rendering and map export.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "kinfu_scene.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "slamadapt/slam/params.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

using slamadapt::Frame;
using test::BoxRoom;

constexpr int kWidth = 320;
constexpr int kHeight = 240;

/// Small volume and a room-sized cube so that tests stay fast (also under ASan).
ParamSet test_params() {
  return {{"volume_resolution", std::int64_t{128}}, {"volume_size", 6.0}, {"mu", 0.1}};
}

double position_error(const TrackResult& r, const Frame& f) {
  return (r.T_world_cam.translation() - f.T_world_cam_gt->translation()).norm();
}

double rotation_error_deg(const TrackResult& r, const Frame& f) {
  const Eigen::Matrix3d d = r.T_world_cam.linear().transpose() * f.T_world_cam_gt->linear();
  return std::acos(std::clamp((d.trace() - 1.0) * 0.5, -1.0, 1.0)) * 180.0 / M_PI;
}

class KinfuSceneTest : public ::testing::Test {
 protected:
  Frame frame(int i) const { return room_.render(BoxRoom::path_pose(i), kWidth, kHeight, i / 30.0); }

  /// Runs frames [first, last) and returns the largest position error.
  double run(int first, int last, TrackingStatus* worst = nullptr) {
    double max_err = 0.0;
    for (int i = first; i < last; ++i) {
      const Frame f = frame(i);
      const TrackResult r = kinfu_.process(f);
      if (worst != nullptr && int(r.status) > int(*worst)) *worst = r.status;
      max_err = std::max(max_err, position_error(r, f));
    }
    return max_err;
  }

  BoxRoom room_;
  KinfuPipeline kinfu_;
};

TEST_F(KinfuSceneTest, TracksSmoothMotionOfTheSyntheticRoom) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  TrackingStatus worst = TrackingStatus::kOk;
  double max_rot = 0.0;
  for (int i = 0; i < 40; ++i) {
    const Frame f = frame(i);
    const TrackResult r = kinfu_.process(f);
    worst = std::max(worst, r.status);
    EXPECT_LT(position_error(r, f), 0.01) << "frame " << i << ": " << r.note;
    max_rot = std::max(max_rot, rotation_error_deg(r, f));
    EXPECT_TRUE(r.integrated);
    EXPECT_GT(r.timings.total_ms, 0.0);
  }
  EXPECT_EQ(worst, TrackingStatus::kOk);
  EXPECT_LT(max_rot, 0.5);
  // The path really moves (a tracker that returned the start pose would fail above).
  EXPECT_GT((BoxRoom::path_pose(39).translation() - BoxRoom::path_pose(0).translation()).norm(),
            0.1);
}

/// A camera that turns on the spot by 3 degrees a frame (yaw), drifting slightly sideways.
Eigen::Isometry3d turning_pose(int i) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(i * 3.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.002 * i, 0.0, 0.0);
  return T;
}

/// Turns 120 degrees in a 3 m volume: the walls it ends up facing lie outside the volume where it
/// was first placed. Returns the last frame's result and its frame.
std::pair<TrackResult, Frame> turn_in_small_volume(KinfuPipeline& kinfu, bool volume_shift) {
  const BoxRoom room;
  kinfu.start({{"volume_resolution", std::int64_t{96}}, {"volume_size", 3.0}, {"mu", 0.1},
               {"volume_shift", volume_shift}},
              turning_pose(0));
  std::pair<TrackResult, Frame> last;
  for (int i = 0; i <= 40; ++i) {
    last.second = room.render(turning_pose(i), kWidth, kHeight, i / 30.0);
    last.first = kinfu.process(last.second);
  }
  return last;
}

TEST_F(KinfuSceneTest, VolumeFollowsTheCameraThroughALargeTurn) {
  const auto [r, f] = turn_in_small_volume(kinfu_, true);
  const KinfuStats stats = kinfu_.stats();
  EXPECT_GE(stats.volume_shifts, 1);
  EXPECT_EQ(stats.map_restarts, 0);
  EXPECT_LT(position_error(r, f), 0.03) << r.note;
  EXPECT_LT(rotation_error_deg(r, f), 2.0) << r.note;
  EXPECT_GT(stats.last_model_coverage, 0.6) << r.note;
}

TEST_F(KinfuSceneTest, FixedVolumeLosesTheModelInTheSameTurn) {
  // The counter-case of the test above: without shifting, the same turn leaves the volume, so the
  // scenario really needs the shift.
  const auto [r, f] = turn_in_small_volume(kinfu_, false);
  const KinfuStats stats = kinfu_.stats();
  EXPECT_EQ(stats.volume_shifts, 0);
  EXPECT_TRUE(stats.last_model_coverage < 0.4 || stats.map_restarts > 0 ||
              r.status != TrackingStatus::kOk)
      << "coverage " << stats.last_model_coverage;
}

TEST_F(KinfuSceneTest, LiveParameterChangeTakesEffectAtTheNextFrameAndKeepsTheMap) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  EXPECT_LT(run(0, 15), 0.01);
  const std::int64_t voxels_before = kinfu_.stats().observed_voxels;
  ASSERT_GT(voxels_before, 10000);

  // integration_rate 1 -> 30: the very next frame (the 16th tracked) is tracked but not fused;
  // compute_size_ratio 2 -> 1: tracked at 320x240 instead of 160x120 from the next frame on.
  const ApplyResult applied = kinfu_.apply_params(
      {{"integration_rate", std::int64_t{30}}, {"compute_size_ratio", std::int64_t{1}}});
  EXPECT_EQ(applied.cost, ApplyMode::kLive);
  EXPECT_EQ(applied.changed.size(), 2u);
  EXPECT_EQ(std::get<std::int64_t>(kinfu_.params().at("integration_rate")), 30);

  const Frame f = frame(15);
  const TrackResult r = kinfu_.process(f);
  EXPECT_FALSE(r.integrated);
  EXPECT_EQ(r.status, TrackingStatus::kOk) << r.note;
  EXPECT_FALSE(r.map_restarted);
  EXPECT_LT(position_error(r, f), 0.015);
  EXPECT_EQ(kinfu_.stats().observed_voxels, voxels_before);  // same map, nothing added

  // The map still predicts the scene where the camera is.
  IntensityImage grey(kWidth, kHeight);
  DepthImage depth(kWidth, kHeight);
  EXPECT_GT(kinfu_.render(*f.T_world_cam_gt, f.intrinsics, grey, depth), 0.8);

  // Back to fusing every frame: the next frame is fused again and tracking holds.
  kinfu_.apply_params({{"integration_rate", std::int64_t{1}}});
  const TrackResult r2 = kinfu_.process(frame(16));
  EXPECT_TRUE(r2.integrated);
  EXPECT_LT(run(17, 30), 0.015);
}

TEST_F(KinfuSceneTest, ResampleChangeKeepsPoseAndMap) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  EXPECT_LT(run(0, 12), 0.01);
  const ApplyResult applied =
      kinfu_.apply_params({{"volume_resolution", std::int64_t{96}}, {"mu", 0.12}});
  EXPECT_EQ(applied.cost, ApplyMode::kResample);
  EXPECT_EQ(kinfu_.stats().resamples, 1);
  const Frame f = frame(12);
  IntensityImage grey(kWidth, kHeight);
  DepthImage depth(kWidth, kHeight);
  EXPECT_GT(kinfu_.render(*f.T_world_cam_gt, f.intrinsics, grey, depth), 0.8);
  TrackingStatus worst = TrackingStatus::kOk;
  EXPECT_LT(run(12, 25, &worst), 0.02);
  EXPECT_EQ(worst, TrackingStatus::kOk);
}

TEST_F(KinfuSceneTest, InvalidParameterIsRejectedWithNameAndRangeAndChangesNothing) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  const ParamSet before = kinfu_.params();
  try {
    kinfu_.apply_params({{"icp_iterations_l0", std::int64_t{3}}, {"mu", 7.5}});
    FAIL() << "expected ParamError";
  } catch (const ParamError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'mu'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("[0.005, 0.5] m"), std::string::npos) << msg;
  }
  EXPECT_EQ(kinfu_.params(), before);  // the valid half was not applied either

  try {
    kinfu_.apply_params({{"compute_size_ratio", std::int64_t{3}}});
    FAIL() << "expected ParamError";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("one of {1, 2, 4, 8}"), std::string::npos) << e.what();
  }
  EXPECT_THROW(kinfu_.apply_params({{"icp_iterations_l0", 2.5}}), ParamError);
  EXPECT_THROW(kinfu_.apply_params({{"no_such_parameter", true}}), ParamError);
  EXPECT_THROW(kinfu_.start({{"volume_resolution", std::int64_t{4096}}}, Eigen::Isometry3d::Identity()),
               ParamError);
}

TEST_F(KinfuSceneTest, FramesWithoutValidDepthAreReportedAndTrackingContinues) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  EXPECT_LT(run(0, 10), 0.01);
  const TrackResult last_good = kinfu_.process(frame(10));

  Frame empty = frame(11);
  std::fill(empty.depth_m.pixels.begin(), empty.depth_m.pixels.end(), 0.0f);
  const TrackResult r0 = kinfu_.process(empty);
  EXPECT_EQ(r0.status, TrackingStatus::kLost);
  EXPECT_NE(r0.note.find("no valid depth"), std::string::npos) << r0.note;
  EXPECT_TRUE(r0.T_world_cam.isApprox(last_good.T_world_cam));
  EXPECT_FALSE(r0.integrated);

  Frame nan = frame(12);
  std::fill(nan.depth_m.pixels.begin(), nan.depth_m.pixels.end(),
            std::numeric_limits<float>::quiet_NaN());
  const TrackResult r1 = kinfu_.process(nan);
  EXPECT_EQ(r1.status, TrackingStatus::kLost);
  EXPECT_NE(r1.note.find("no valid depth"), std::string::npos) << r1.note;

  // Half of the depth NaN: still tracked.
  Frame half_nan = frame(13);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth / 2; ++x) half_nan.depth_m(x, y) = std::nanf("");
  }
  const TrackResult r2 = kinfu_.process(half_nan);
  EXPECT_NE(r2.status, TrackingStatus::kLost) << r2.note;
  EXPECT_LT(position_error(r2, half_nan), 0.015);

  // Mismatched depth and intensity sizes: rejected with the sizes named.
  Frame mismatch = frame(14);
  mismatch.depth_m.resize(100, 100);
  const TrackResult r3 = kinfu_.process(mismatch);
  EXPECT_EQ(r3.status, TrackingStatus::kLost);
  EXPECT_NE(r3.note.find("100x100"), std::string::npos) << r3.note;

  EXPECT_LT(run(14, 22), 0.015);
  EXPECT_EQ(kinfu_.stats().map_restarts, 0);
}

TEST_F(KinfuSceneTest, ResolutionChangeMidStreamKeepsTracking) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  EXPECT_LT(run(0, 10), 0.01);
  const Frame large = room_.render(BoxRoom::path_pose(10), 640, 480);
  const TrackResult r = kinfu_.process(large);
  EXPECT_NE(r.status, TrackingStatus::kLost) << r.note;
  EXPECT_NE(r.note.find("resolution changed from 320x240 to 640x480"), std::string::npos)
      << r.note;
  EXPECT_LT(position_error(r, large), 0.015);
  for (int i = 11; i < 16; ++i) {
    const Frame f = room_.render(BoxRoom::path_pose(i), 640, 480);
    EXPECT_LT(position_error(kinfu_.process(f), f), 0.015) << "frame " << i;
  }
  // And back to full size.
  EXPECT_LT(run(16, 20), 0.015);
}

TEST_F(KinfuSceneTest, LossIsReportedAndRecoveryRestartsTheMapAtTheLastGoodPose) {
  ParamSet params = test_params();
  params["lost_frames_before_restart"] = std::int64_t{3};
  kinfu_.start(params, BoxRoom::path_pose(0));
  EXPECT_LT(run(0, 10), 0.01);
  const TrackResult good = kinfu_.process(frame(10));
  // The camera is suddenly somewhere else (a kidnap): near the far wall looking back at the boxes,
  // a view that does not match the model seen from the last good pose.
  Eigen::Isometry3d kidnapped = BoxRoom::path_pose(10);
  kidnapped.translation() = Eigen::Vector3d(0.2, 0.0, 3.2);
  kidnapped.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
  int lost = 0;
  bool restarted = false;
  for (int i = 0; i < 3; ++i) {
    const TrackResult r = kinfu_.process(room_.render(kidnapped, kWidth, kHeight));
    EXPECT_EQ(r.status, TrackingStatus::kLost) << r.note;
    EXPECT_FALSE(r.note.empty());
    lost += r.status == TrackingStatus::kLost ? 1 : 0;
    restarted = restarted || r.map_restarted;
    // Never a silent jump: the reported pose stays at the last good one.
    EXPECT_TRUE(r.T_world_cam.isApprox(good.T_world_cam, 1e-9));
  }
  EXPECT_EQ(lost, 3);
  EXPECT_TRUE(restarted);
  EXPECT_EQ(kinfu_.stats().map_restarts, 1);
  // Tracking resumes against the restarted map at the kidnapped view.
  const TrackResult next = kinfu_.process(room_.render(kidnapped, kWidth, kHeight));
  EXPECT_NE(next.status, TrackingStatus::kLost) << next.note;
  EXPECT_FALSE(next.map_restarted);
}

TEST_F(KinfuSceneTest, RenderPredictsDepthAndIntensityAtAnotherPose) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  EXPECT_LT(run(0, 20), 0.01);
  Eigen::Isometry3d T = BoxRoom::path_pose(10);
  T.translate(Eigen::Vector3d(0.05, -0.03, 0.1));
  const Frame truth = room_.render(T, kWidth, kHeight);
  IntensityImage grey(kWidth, kHeight);
  DepthImage depth(kWidth, kHeight);
  const double valid = kinfu_.render(T, truth.intrinsics, grey, depth);
  EXPECT_GT(valid, 0.8);
  double depth_err = 0.0, grey_err = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (!(depth.pixels[i] > 0.0f)) continue;
    depth_err += std::abs(depth.pixels[i] - truth.depth_m.pixels[i]);
    grey_err += std::abs(double(grey.pixels[i]) - double(truth.intensity.pixels[i]));
    ++n;
  }
  ASSERT_GT(n, 0);
  EXPECT_LT(depth_err / n, 0.02);   // metres
  EXPECT_LT(grey_err / n, 12.0);    // grey levels (the TSDF blurs the texture a little)

  // An empty image size renders nothing; a fresh pipeline has no map.
  IntensityImage none;
  DepthImage none_d;
  EXPECT_EQ(kinfu_.render(T, truth.intrinsics, none, none_d), 0.0);
  KinfuPipeline fresh;
  EXPECT_EQ(fresh.render(T, truth.intrinsics, grey, depth), 0.0);
}

TEST_F(KinfuSceneTest, ExportMapWritesSurfacePointsAsPly) {
  kinfu_.start(test_params(), BoxRoom::path_pose(0));
  run(0, 5);
  const auto path = test::scratch_dir("ply") / "map.ply";
  kinfu_.export_map(path.string());
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  std::size_t count = 0;
  while (std::getline(in, line) && line != "end_header") {
    if (line.rfind("element vertex ", 0) == 0) count = std::stoul(line.substr(15));
  }
  ASSERT_GT(count, 3000u);
  // Every point lies on a surface of the room (within a voxel or two).
  const BoxRoom room;
  std::size_t near = 0;
  for (std::size_t i = 0; i < count; ++i) {
    float xyzn[6];
    std::uint8_t rgb[3];
    in.read(reinterpret_cast<char*>(xyzn), sizeof(xyzn));
    in.read(reinterpret_cast<char*>(rgb), sizeof(rgb));
    ASSERT_TRUE(in);
    // Distance to the surface along the normal, found by casting from a point off the surface.
    const Eigen::Vector3d p(xyzn[0], xyzn[1], xyzn[2]);
    const Eigen::Vector3d nrm(xyzn[3], xyzn[4], xyzn[5]);
    double t = 0.0, grey = 0.0;
    if (room.intersect(p + 0.2 * nrm, -nrm, t, grey) && std::abs(t - 0.2) < 0.05) ++near;
  }
  EXPECT_GT(double(near) / double(count), 0.9);
  EXPECT_THROW(kinfu_.export_map("/nonexistent-dir/map.ply"), std::runtime_error);
}

TEST(KinfuFactory, MakesTheBuiltInPipelineAndNamesWhatIsKnown) {
  auto p = make_pipeline("kinfu");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->name(), "kinfu");
  try {
    (void)make_pipeline("nope");
    FAIL();
  } catch (const UnknownPipelineError& e) {
    EXPECT_NE(std::string(e.what()).find("kinfu"), std::string::npos);
  }
  register_pipeline("test-prefix:", [](std::string_view arg) {
    EXPECT_EQ(arg, "xyz");
    return make_kinfu_pipeline();
  });
  EXPECT_NE(make_pipeline("test-prefix:xyz"), nullptr);
}

TEST(KinfuParams, DescribesTheDesignSpaceWithRangesDefaultsAndApplyModes) {
  const auto d = kinfu_param_descriptions();
  for (const char* name :
       {"compute_size_ratio", "volume_resolution", "volume_size", "mu", "icp_threshold",
        "icp_iterations_l0", "icp_iterations_l1", "icp_iterations_l2", "tracking_rate",
        "integration_rate", "depth_cutoff", "icp_rgb_weight", "photometric", "threads"}) {
    const ParamDescription* p = find_param(d, name);
    ASSERT_NE(p, nullptr) << name;
    EXPECT_EQ(check_param(*p, p->default_value), "") << name;
    EXPECT_FALSE(p->doc.empty()) << name;
  }
  EXPECT_EQ(find_param(d, "volume_resolution")->apply, ApplyMode::kResample);
  EXPECT_EQ(find_param(d, "compute_size_ratio")->apply, ApplyMode::kLive);
  EXPECT_EQ(find_param(d, "icp_iterations_l0")->apply, ApplyMode::kLive);
  EXPECT_EQ(find_param(d, "volume_size")->unit, "m");
}

}  // namespace
}  // namespace slamadapt::slam
