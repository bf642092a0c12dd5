// The plugin loader (plugin_abi.h, PluginPipeline) with the real OpenCV RGB-D odometry plugin on
// a synthetic room rendered analytically, and with deliberately broken plugins.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>

#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/plugin.hpp"
#include "test_data.hpp"

#ifndef SLAMADAPT_OPENCV_RGBD_PLUGIN
#error "SLAMADAPT_OPENCV_RGBD_PLUGIN must be defined by slam/plugins/CMakeLists.txt"
#endif

namespace slamadapt::slam {
namespace {

const std::string kPlugin = SLAMADAPT_OPENCV_RGBD_PLUGIN;

/// A room (5 planes) with a smooth texture, seen by a pinhole camera: exact depth and intensity.
struct Room {
  struct Plane {
    Eigen::Vector3d n;
    double c;  // n . p = c
  };
  std::vector<Plane> planes = {{{0, 0, 1}, 3.0},  {{0, 1, 0}, 1.0},  {{0, 1, 0}, -1.1},
                               {{1, 0, 0}, -1.3}, {{1, 0, 0}, 1.5}};

  static double texture(const Eigen::Vector3d& p) {
    return 128.0 + 50.0 * std::sin(5.0 * p.x() + 1.0) * std::cos(4.0 * p.y()) +
           40.0 * std::sin(6.0 * p.z() + 2.0 * p.y());
  }

  Frame render(const Eigen::Isometry3d& T_world_cam, int width, int height, double t_s) const {
    Frame frame;
    frame.t_s = t_s;
    frame.intrinsics = Intrinsics{}.scaled(double(width) / 640.0);
    frame.intensity = IntensityImage(width, height);
    frame.depth_m = DepthImage(width, height);
    const Intrinsics& K = frame.intrinsics;
    const Eigen::Vector3d o = T_world_cam.translation();
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const Eigen::Vector3d d_cam((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
        const Eigen::Vector3d d = T_world_cam.linear() * d_cam;
        double s_best = std::numeric_limits<double>::infinity();
        for (const Plane& plane : planes) {
          const double nd = plane.n.dot(d);
          if (std::abs(nd) < 1e-12) continue;
          const double s = (plane.c - plane.n.dot(o)) / nd;
          if (s > 0.0 && s < s_best) s_best = s;
        }
        frame.depth_m(u, v) = float(s_best);  // d_cam.z == 1: s is the depth
        frame.intensity(u, v) =
            std::uint8_t(std::clamp(texture(o + s_best * d), 0.0, 255.0));
      }
    }
    frame.T_world_cam_gt = T_world_cam;
    return frame;
  }
};

Eigen::Isometry3d pose_at(int k) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.008 * k, -0.004 * k, 0.006 * k);
  T.linear() = (Eigen::AngleAxisd(0.5 * k * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.3 * k * std::numbers::pi / 180.0, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

std::string load_error(const std::string& path) {
  try {
    (void)PluginPipeline::load(path);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "loaded";
}

TEST(PluginLoader, SaysWhenTheFileDoesNotExist) {
  EXPECT_EQ(load_error("/nonexistent/libnothing.so"),
            "plugin '/nonexistent/libnothing.so': file not found");
}

TEST(PluginLoader, SaysWhenTheFileIsNotASharedLibrary) {
  const auto path = test::scratch_dir("notlib") / "libfake.so";
  std::ofstream(path) << "not an ELF file\n";
  const std::string error = load_error(path.string());
  EXPECT_NE(error.find("cannot load shared library"), std::string::npos) << error;
}

TEST(PluginLoader, SaysWhenTheEntrySymbolIsMissing) {
  const std::string error = load_error(SLAMADAPT_TEST_NO_ENTRY_PLUGIN);
  EXPECT_NE(error.find("not a slamadapt plugin: symbol 'slamadapt_plugin_entry' not found"),
            std::string::npos)
      << error;
}

TEST(PluginLoader, RefusesAnotherAbiVersion) {
  const std::string error = load_error(SLAMADAPT_TEST_WRONG_ABI_PLUGIN);
  EXPECT_NE(error.find("ABI version mismatch: the plugin was built for ABI version 42, this "
                       "slamadapt speaks version 1"),
            std::string::npos)
      << error;
}

TEST(OpenCvPlugin, DescribesItsParameters) {
  const auto pipeline = PluginPipeline::load(kPlugin);
  EXPECT_EQ(pipeline->name(), "opencv-rgbd-odometry");
  const auto params = pipeline->describe_params();
  ASSERT_GE(params.size(), 8u);
  const auto method = std::find_if(params.begin(), params.end(),
                                   [](const ParamDescription& d) { return d.name == "method"; });
  ASSERT_NE(method, params.end());
  EXPECT_EQ(method->type, ParamType::kChoice);
  EXPECT_EQ(method->apply, ApplyMode::kReinit);
  EXPECT_EQ(method->choices, (std::vector<std::string>{"rgbd_icp", "icp", "rgbd"}));
  const auto depth = std::find_if(params.begin(), params.end(), [](const ParamDescription& d) {
    return d.name == "max_depth_m";
  });
  ASSERT_NE(depth, params.end());
  EXPECT_EQ(depth->type, ParamType::kReal);
  EXPECT_EQ(depth->apply, ApplyMode::kLive);
  EXPECT_EQ(std::get<double>(depth->default_value), 4.0);
  EXPECT_EQ(pipeline->params().size(), params.size());
}

TEST(OpenCvPlugin, IsMadeByTheFactoryFromAPluginName) {
  const auto pipeline = make_pipeline("plugin:" + kPlugin);
  ASSERT_NE(pipeline, nullptr);
  EXPECT_EQ(pipeline->name(), "opencv-rgbd-odometry");
}

TEST(OpenCvPlugin, RejectsAnOutOfRangeParameterNamingIt) {
  const auto pipeline = PluginPipeline::load(kPlugin);
  try {
    pipeline->start({{"max_depth_m", 100.0}}, Eigen::Isometry3d::Identity());
    FAIL() << "no ParamError";
  } catch (const ParamError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("max_depth_m"), std::string::npos) << what;
    EXPECT_NE(what.find("20"), std::string::npos) << what;  // the range's upper bound
  }
  TrackResult r = pipeline->process(Room{}.render(pose_at(0), 160, 120, 0.0));
  EXPECT_EQ(r.status, TrackingStatus::kLost);
  EXPECT_EQ(r.note, "pipeline not started");
}

TEST(OpenCvPlugin, TracksASyntheticRoomAndReportsItsAte) {
  const auto pipeline = PluginPipeline::load(kPlugin);
  const Room room;
  pipeline->start({}, pose_at(0));
  Trajectory gt;
  Trajectory est;
  for (int k = 0; k < 30; ++k) {
    const Frame frame = room.render(pose_at(k), 160, 120, k / 30.0);
    const TrackResult r = pipeline->process(frame);
    EXPECT_EQ(r.status, TrackingStatus::kOk) << "frame " << k << ": " << r.note;
    EXPECT_GT(r.timings.total_ms, 0.0);
    gt.push_back(StampedPose::from_isometry(frame.t_s, *frame.T_world_cam_gt));
    est.push_back(StampedPose::from_isometry(frame.t_s, r.T_world_cam));
  }
  const AteResult ate = compute_ate(gt, est);
  EXPECT_EQ(ate.translation_m.count, 30u);
  EXPECT_LT(ate.translation_m.rmse, 0.01);
  // Not aligned: the chained pose itself must follow the camera (it started at the true pose).
  EXPECT_LT((est.back().t_world_cam - gt.back().t_world_cam).norm(), 0.02);
}

TEST(OpenCvPlugin, ReportsTrackingQualityAsUnknown) {
  // The plugin ABI has no tracking measurements: a tracked frame says so with NaN, not with a
  // made-up value a policy would act on.
  const auto pipeline = PluginPipeline::load(kPlugin);
  const Room room;
  pipeline->start({}, pose_at(0));
  (void)pipeline->process(room.render(pose_at(0), 160, 120, 0.0));
  const TrackResult r = pipeline->process(room.render(pose_at(1), 160, 120, 1 / 30.0));
  ASSERT_EQ(r.status, TrackingStatus::kOk) << r.note;
  EXPECT_TRUE(std::isnan(r.quality.inlier_fraction));
  EXPECT_TRUE(std::isnan(r.quality.residual_m));
  EXPECT_TRUE(std::isnan(r.quality.model_coverage));
  EXPECT_TRUE(std::isnan(r.quality.valid_depth_fraction));
  EXPECT_TRUE(std::isnan(r.quality.pose_change_m));
  EXPECT_TRUE(std::isnan(r.quality.pose_change_deg));
}

TEST(OpenCvPlugin, AppliesParametersLiveAndKeepsTracking) {
  const auto pipeline = PluginPipeline::load(kPlugin);
  const Room room;
  pipeline->start({}, pose_at(0));
  int k = 0;
  for (; k < 8; ++k) (void)pipeline->process(room.render(pose_at(k), 160, 120, k / 30.0));

  const ApplyResult live = pipeline->apply_params({{"iterations", std::int64_t(4)},
                                                   {"max_depth_diff_m", 0.05},
                                                   {"max_depth_m", 4.0}});  // unchanged value
  EXPECT_EQ(live.cost, ApplyMode::kLive);
  EXPECT_EQ(live.changed, (std::vector<std::string>{"iterations", "max_depth_diff_m"}));
  EXPECT_EQ(std::get<std::int64_t>(pipeline->params().at("iterations")), 4);
  for (; k < 14; ++k) {
    const TrackResult r = pipeline->process(room.render(pose_at(k), 160, 120, k / 30.0));
    EXPECT_EQ(r.status, TrackingStatus::kOk) << r.note;
  }

  const ApplyResult reinit = pipeline->apply_params({{"method", std::string("icp")}});
  EXPECT_EQ(reinit.cost, ApplyMode::kReinit);
  TrackResult last;
  for (; k < 20; ++k) {
    last = pipeline->process(room.render(pose_at(k), 160, 120, k / 30.0));
    EXPECT_EQ(last.status, TrackingStatus::kOk) << last.note;
  }
  // The pose survived both changes.
  EXPECT_LT((last.T_world_cam.translation() - pose_at(k - 1).translation()).norm(), 0.02);

  EXPECT_THROW(pipeline->apply_params({{"pyramid_levels", std::int64_t(9)}}), ParamError);
  EXPECT_THROW(pipeline->apply_params({{"no_such_param", 1.0}}), ParamError);
  EXPECT_EQ(std::get<std::int64_t>(pipeline->params().at("pyramid_levels")), 4);
}

TEST(OpenCvPlugin, ReportsBadFramesAndRecovers) {
  const auto pipeline = PluginPipeline::load(kPlugin);
  const Room room;
  pipeline->start({}, pose_at(0));
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(pipeline->process(room.render(pose_at(k), 160, 120, k / 30.0)).status,
              TrackingStatus::kOk);
  }
  Frame no_depth = room.render(pose_at(4), 160, 120, 4 / 30.0);
  std::fill(no_depth.depth_m.pixels.begin(), no_depth.depth_m.pixels.end(), 0.0f);
  TrackResult r = pipeline->process(no_depth);
  EXPECT_EQ(r.status, TrackingStatus::kLost);
  EXPECT_NE(r.note.find("no valid depth"), std::string::npos) << r.note;

  Frame nan_depth = room.render(pose_at(5), 160, 120, 5 / 30.0);
  std::fill(nan_depth.depth_m.pixels.begin(), nan_depth.depth_m.pixels.end(),
            std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(pipeline->process(nan_depth).status, TrackingStatus::kLost);

  r = pipeline->process(room.render(pose_at(6), 160, 120, 6 / 30.0));
  EXPECT_EQ(r.status, TrackingStatus::kOk) << r.note;
  EXPECT_LT((r.T_world_cam.translation() - pose_at(6).translation()).norm(), 0.02);

  r = pipeline->process(room.render(pose_at(7), 80, 60, 7 / 30.0));
  EXPECT_EQ(r.status, TrackingStatus::kLost);
  EXPECT_TRUE(r.map_restarted);
  EXPECT_NE(r.note.find("resolution changed to 80x60"), std::string::npos) << r.note;
  r = pipeline->process(room.render(pose_at(8), 80, 60, 8 / 30.0));
  EXPECT_EQ(r.status, TrackingStatus::kOk) << r.note;

  Frame mismatched = room.render(pose_at(9), 80, 60, 9 / 30.0);
  mismatched.depth_m.resize(40, 30);
  EXPECT_EQ(pipeline->process(mismatched).status, TrackingStatus::kLost);
}

TEST(OpenCvPlugin, ExportsTheReferenceFrameAsPly) {
  const auto pipeline = PluginPipeline::load(kPlugin);
  const Room room;
  pipeline->start({}, pose_at(0));
  (void)pipeline->process(room.render(pose_at(0), 80, 60, 0.0));
  const auto path = test::scratch_dir("export") / "map.ply";
  pipeline->export_map(path.string());
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "ply");
  IntensityImage intensity(80, 60);
  DepthImage depth(80, 60);
  EXPECT_EQ(pipeline->render(pose_at(0), Intrinsics{}, intensity, depth), 0.0);  // no render
}

}  // namespace
}  // namespace slamadapt::slam
