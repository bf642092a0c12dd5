// The `dds:` source with sensor_msgs/CameraInfo, on loopback (domain 158): frames are refused until
// a CameraInfo has arrived (said once), then they carry its K; and end to end, `slamadapt run
// --source dds:...` on a camera that publishes images and CameraInfo runs SLAM (ATE against the
// camera's ground truth); a profile file made for another camera is warned about at the first
// frame, and refused there with --profiles-strict. The camera is a second process rendering the
// synthetic scene.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "dds_test_util.hpp"
#include "sensor_msgs.h"
#include "slamadapt/runtime/dds/dds_source.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using namespace slamadapt;
using namespace slamadapt::runtime;
using namespace std::chrono_literals;

constexpr int kDomain = 158;

/// Publishes DDS_FRAMES frames of the synthetic scene as mono8 + 32FC1 on rt/<DDS_PREFIX>/color and
/// /depth, and from frame DDS_INFO_FROM on a CameraInfo with the frames' intrinsics on
/// /camera_info; ground truth to DDS_GT (TUM format); one frame every DDS_PERIOD_MS (default 40).
/// With DDS_PACE_FILE (a run's trajectory.txt) each frame after the CameraInfo also waits until
/// that run has all but two of the frames before it in its trajectory (at most 10 s), so that a
/// run as slow as a sanitizer build makes it processes the frames a fast one does.
int synthetic_camera_role() {
  const std::string prefix = "rt/" + slamadapt::test::env_or("DDS_PREFIX", "cam");
  const int frames = slamadapt::test::env_int("DDS_FRAMES", 60);
  const int info_from = slamadapt::test::env_int("DDS_INFO_FROM", 0);
  const std::string config = "file://" + slamadapt::test::dds_loopback_file();
  const dds_entity_t d = dds_create_domain(kDomain, config.c_str());
  const dds_entity_t p = dds_create_participant(kDomain, nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
  const auto writer = [&](const dds_topic_descriptor_t* desc, const std::string& name) {
    return dds_create_writer(p, dds_create_topic(p, desc, name.c_str(), nullptr, nullptr), q, nullptr);
  };
  const dds_entity_t cw = writer(&sensor_msgs_msg_dds__Image__desc, prefix + "/color");
  const dds_entity_t dw = writer(&sensor_msgs_msg_dds__Image__desc, prefix + "/depth");
  const dds_entity_t iw = writer(&sensor_msgs_msg_dds__CameraInfo__desc, prefix + "/camera_info");
  dds_delete_qos(q);
  // Wait for the source's readers (best-effort: what is written before they match is lost).
  for (int i = 0; i < 12000; ++i) {
    dds_publication_matched_status_t a{}, b{};
    dds_get_publication_matched_status(cw, &a);
    dds_get_publication_matched_status(dw, &b);
    if (a.current_count > 0 && b.current_count > 0) break;
    std::this_thread::sleep_for(10ms);
  }
  if (!slamadapt::test::wait_for_go_file()) return 2;
  std::this_thread::sleep_for(200ms);
  auto source = open_source("synthetic:handheld?frames=" + std::to_string(frames) +
                            "&width=160&height=120");
  std::ofstream gt(slamadapt::test::env_or("DDS_GT", "/dev/null"));
  gt.precision(9);
  Frame f;
  for (int k = 0; source->next(f).status == PullStatus::kFrame; ++k) {
    const double t = 1000.0 + k / 30.0;
    sensor_msgs_msg_dds__Image_ img{};
    img.header.stamp.sec = std::int32_t(t);
    img.header.stamp.nanosec = std::uint32_t(std::lround((t - std::floor(t)) * 1e9));
    img.header.frame_id = const_cast<char*>("camera");
    img.width = std::uint32_t(f.width());
    img.height = std::uint32_t(f.height());
    img.encoding = const_cast<char*>("mono8");
    img.step = img.width;
    std::vector<std::uint8_t> grey(std::size_t(f.width()) * f.height());
    for (int y = 0; y < f.height(); ++y) std::memcpy(&grey[std::size_t(y) * f.width()], f.intensity.row(y), f.width());
    img.data._buffer = grey.data();
    img.data._length = img.data._maximum = std::uint32_t(grey.size());
    dds_write(cw, &img);
    std::vector<std::uint8_t> depth(grey.size() * 4);
    for (int y = 0; y < f.height(); ++y) {
      for (int x = 0; x < f.width(); ++x) {
        const float m = f.depth_m(x, y);
        std::memcpy(&depth[(std::size_t(y) * f.width() + x) * 4], &m, 4);
      }
    }
    img.encoding = const_cast<char*>("32FC1");
    img.step = img.width * 4;
    img.data._buffer = depth.data();
    img.data._length = img.data._maximum = std::uint32_t(depth.size());
    dds_write(dw, &img);
    if (k >= info_from) {
      sensor_msgs_msg_dds__CameraInfo_ info{};
      info.header = img.header;
      info.width = img.width;
      info.height = img.height;
      info.distortion_model = const_cast<char*>("plumb_bob");
      info.k[0] = f.intrinsics.fx;
      info.k[2] = f.intrinsics.cx;
      info.k[4] = f.intrinsics.fy;
      info.k[5] = f.intrinsics.cy;
      info.k[8] = 1.0;
      dds_write(iw, &info);
    }
    if (f.T_world_cam_gt) {
      const Eigen::Quaterniond qr(f.T_world_cam_gt->rotation());
      const Eigen::Vector3d tr = f.T_world_cam_gt->translation();
      gt << std::fixed << t << ' ' << tr.x() << ' ' << tr.y() << ' ' << tr.z() << ' ' << qr.x()
         << ' ' << qr.y() << ' ' << qr.z() << ' ' << qr.w() << '\n';
    }
    const int period_ms = slamadapt::test::env_int("DDS_PERIOD_MS", 40);
    std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
    if (const std::string pace = slamadapt::test::env_or("DDS_PACE_FILE", ""); !pace.empty()) {
      const int after_info = k + 1 - info_from;  // frames sent that the run can have taken
      const auto until = std::chrono::steady_clock::now() + 10s;
      while (std::chrono::steady_clock::now() < until) {
        std::ifstream trajectory(pace);
        int poses = 0;
        for (std::string line; std::getline(trajectory, line);) {
          poses += !line.empty() && line[0] != '#';
        }
        if (poses >= after_info - 2) break;
        std::this_thread::sleep_for(20ms);
      }
    }
  }
  gt.flush();
  std::printf("{\"done\": true}\n");
  std::fflush(stdout);
  std::this_thread::sleep_for(300ms);
  dds_delete(d);
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"synthetic_camera", &synthetic_camera_role}});

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(DdsCameraInfo, FramesAreRefusedUntilCameraInfoThenCarryItsK) {
  EXPECT_STREQ(sensor_msgs_msg_dds__CameraInfo__desc.m_typename, "sensor_msgs::msg::dds_::CameraInfo_");
  EXPECT_EQ(sensor_msgs_msg_dds__CameraInfo__desc.m_nkeys, 0u);
  DdsSourceOptions o;
  o.dds = slamadapt::test::loopback_options(kDomain);
  o.colour_topic = "rt/info_test/color";
  o.depth_topic = "rt/info_test/depth";
  o.camera_info_topic = "rt/info_test/camera_info";
  o.idle_timeout_s = 5.0;
  const auto source = make_dds_source(o);
  const fs::path go = slamadapt::test::scratch_dir("camera") / "go";
  slamadapt::test::ChildProcess camera("synthetic_camera", {{"DDS_PREFIX", "info_test"},
                                                            {"DDS_FRAMES", "30"},
                                                            {"DDS_INFO_FROM", "8"},
                                                            {"DDS_GO_FILE", go.string()}});
  ASSERT_TRUE(slamadapt::test::go_when_matched(*source, go)) << "the camera's writers never matched";
  Frame f;
  int skipped = 0, frames = 0;
  std::string reason;
  while (true) {
    const PullResult r = source->next(f);
    if (r.status == PullStatus::kEnd) break;
    if (r.status == PullStatus::kSkipped) {
      ++skipped;
      reason = r.reason;
      EXPECT_EQ(frames, 0) << "refused after a frame was delivered: " << r.reason;
      continue;
    }
    ASSERT_EQ(r.status, PullStatus::kFrame);
    ++frames;
    auto ref = open_source("synthetic:handheld?frames=1&width=160&height=120");
    Frame expected;
    ASSERT_EQ(ref->next(expected).status, PullStatus::kFrame);
    EXPECT_DOUBLE_EQ(f.intrinsics.fx, expected.intrinsics.fx);
    EXPECT_DOUBLE_EQ(f.intrinsics.cy, expected.intrinsics.cy);
  }
  EXPECT_EQ(skipped, 1) << "the refusal is said once";
  EXPECT_NE(reason.find("no sensor_msgs/CameraInfo on rt/info_test/camera_info yet"),
            std::string::npos)
      << reason;
  const DdsSourceCounters* c = dds_source_counters(*source);
  ASSERT_NE(c, nullptr);
  EXPECT_GE(c->refused_no_camera_info, 1u);
  EXPECT_GE(frames, 15) << "frames after the CameraInfo arrived";
  EXPECT_GE(c->camera_infos, 1u);
}

TEST(DdsCameraInfo, ADdsSourceWithCameraInfoRunsSlam) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const std::string program = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
  const std::string uri = "dds:" + std::to_string(kDomain) +
                          "?colour_topic=rt/run_test/color&depth=rt/run_test/depth&camera_info=rt/"
                          "run_test/camera_info&idle_timeout=3&config=" +
                          slamadapt::test::dds_loopback_file();
  const pid_t run = slamadapt::test::spawn_program(
      program, {"run", "--source", uri, "--profiles", "none", "--gate", "every", "--quiet", "--out",
                (dir / "out").string()},
      dir);
  ASSERT_GT(run, 0);
  slamadapt::test::ChildProcess camera(
      "synthetic_camera",
      {{"DDS_PREFIX", "run_test"}, {"DDS_FRAMES", "90"}, {"DDS_INFO_FROM", "3"},
       {"DDS_PERIOD_MS", "80"}, {"DDS_GT", (dir / "gt.txt").string()},
       {"DDS_PACE_FILE", (dir / "out" / "trajectory.txt").string()}});
  EXPECT_NE(camera.next_line(60s).find("done"), std::string::npos);
  EXPECT_EQ(slamadapt::test::wait_exit(run), 0) << slurp(dir / "stderr.txt");
  const std::string trajectory = slurp(dir / "out" / "trajectory.txt");
  int poses = 0;
  for (const char ch : trajectory) poses += ch == '\n';
  // A live source: what SLAM is too slow for is dropped at the DDS reader (keep-last 8), so not
  // every one of the 87 frames after the CameraInfo need be processed; the camera waits for the
  // run (DDS_PACE_FILE), so how many are does not depend on the machine's speed.
  EXPECT_GE(poses, 40) << "processed frames of 90 (the first 3 are refused)";

  const pid_t eval = slamadapt::test::spawn_program(
      program, {"eval", "--gt", (dir / "gt.txt").string(), "--est", (dir / "out" / "trajectory.txt").string(),
                "--json"},
      dir / "out");
  ASSERT_EQ(slamadapt::test::wait_exit(eval), 0) << slurp(dir / "out" / "stderr.txt");
  const auto j = nlohmann::json::parse(slurp(dir / "out" / "stdout.txt"), nullptr, false);
  ASSERT_TRUE(j.contains("ate")) << slurp(dir / "out" / "stdout.txt");
  const double ate = j["ate"]["translation_m"]["rmse"].get<double>();
  std::printf("dds camera_info run: %d poses, ATE %.4f m\n", poses, ate);
  EXPECT_LT(ate, 0.05) << "SLAM on the DDS frames with CameraInfo intrinsics";
}

/// `slamadapt run` on the DDS camera (160x120, 20 frames) with the fr1_rpy profiles (640x480) and
/// `extra`; returns the run's exit status. The dds: source knows its camera only at the first frame.
int run_with_fr1_profiles(const fs::path& dir, const std::string& prefix,
                          const std::vector<std::string>& extra) {
  const std::string program = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
  const std::string uri = "dds:" + std::to_string(kDomain) + "?colour_topic=rt/" + prefix +
                          "/color&depth=rt/" + prefix + "/depth&camera_info=rt/" + prefix +
                          "/camera_info&idle_timeout=3&config=" +
                          slamadapt::test::dds_loopback_file();
  std::vector<std::string> args = {
      "run", "--source", uri, "--profiles",
      std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-tum-fr1_rpy.yaml", "--quiet",
      "--no-plot", "--out", (dir / "out").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const pid_t run = slamadapt::test::spawn_program(program, args, dir);
  if (run <= 0) return -1;
  slamadapt::test::ChildProcess camera(
      "synthetic_camera", {{"DDS_PREFIX", prefix}, {"DDS_FRAMES", "20"}, {"DDS_PERIOD_MS", "40"}});
  EXPECT_NE(camera.next_line(60s).find("done"), std::string::npos);
  return slamadapt::test::wait_exit(run);
}

TEST(DdsCameraInfo, AFileForAnotherCameraIsWarnedAboutAtTheFirstFrame) {
  const fs::path dir = slamadapt::test::scratch_dir("warn");
  ASSERT_EQ(run_with_fr1_profiles(dir, "warn_test", {}), 0) << slurp(dir / "stderr.txt");
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("warning: at the first frame: "), std::string::npos) << err;
  EXPECT_NE(err.find("kinfu-tum-fr1_rpy.yaml: its profiles were measured with camera 640x480"),
            std::string::npos) << err;
  EXPECT_NE(err.find("this source is 160x120"), std::string::npos) << err;
  const std::string events = slurp(dir / "out" / "events.jsonl");
  EXPECT_NE(events.find("\"kind\":\"profiles_warning\""), std::string::npos) << events;
  const auto summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_GT(summary.at("frames").at("processed").get<int>(), 0) << "a warning: the run goes on";
}

TEST(DdsCameraInfo, ProfilesStrictRefusesAnotherCameraAtTheFirstFrame) {
  const fs::path dir = slamadapt::test::scratch_dir("strict");
  EXPECT_NE(run_with_fr1_profiles(dir, "strict_test", {"--profiles-strict"}), 0);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("profiles_refused"), std::string::npos) << err;
  EXPECT_NE(err.find("this source is 160x120"), std::string::npos) << err;
  const auto summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(summary.at("frames").at("processed").get<int>(), 0) << summary.dump(2);
}

}  // namespace
