// Any camera's calibration: a folder recorded the RealSense/7-Scenes way (depth in millimetres,
// fx 585, JPEG colour, calibration.txt) gives the same trajectory error through `slamadapt run` as
// the same frames converted by hand to TUM's depth convention (5000 units per metre). The frames are
// rendered from the synthetic scene into the test's scratch folder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/runtime/sources/tum_writer.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using namespace slamadapt;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Writes `frames` views of the handheld scene (640x480, fx = fy = 585, cx 320, cy 240) twice:
/// `native` with depth in millimetres and calibration.txt, `tum` with the same millimetres x 5 (TUM's
/// 5000 units per metre). Both share the same JPEG colour files, so only the depth convention differs.
void write_folders(const fs::path& native, const fs::path& tum, int frames) {
  const Intrinsics K{585.0, 585.0, 320.0, 240.0};
  const runtime::SyntheticScene scene =
      runtime::SyntheticScene::generate(runtime::SyntheticPreset::kHandheld, 1);
  const runtime::SyntheticTrajectory trajectory(runtime::SyntheticPreset::kHandheld, 1);
  runtime::RenderOptions ro;
  ro.width = 640;
  ro.height = 480;
  ro.noise = true;
  for (const fs::path& f : {native, tum}) {
    fs::create_directories(f / "rgb");
    fs::create_directories(f / "depth");
  }
  std::ofstream rgb_native(native / "rgb.txt"), depth_native(native / "depth.txt"),
      gt_native(native / "groundtruth.txt");
  std::ofstream rgb_tum(tum / "rgb.txt"), depth_tum(tum / "depth.txt"), gt_tum(tum / "groundtruth.txt");
  std::ofstream(native / "calibration.txt") << "# fx fy cx cy depth_scale\n585 585 320 240 1000\n";
  Frame frame;
  for (int k = 0; k < frames; ++k) {
    const double t = 1.0 + k / 30.0;
    ro.noise_seed = std::uint64_t(k);
    scene.render(trajectory.T_world_cam(k / 30.0), K, frame, ro);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.6f", t);
    const cv::Mat rgb(480, 640, CV_8UC3, frame.colour.data());
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::Mat mm(480, 640, CV_16UC1), tum5000(480, 640, CV_16UC1);
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const float z = frame.depth_m(u, v);
        const int units = valid_depth(z) && z < 13.0f ? int(std::lround(z * 1000.0f)) : 0;
        mm.at<std::uint16_t>(v, u) = std::uint16_t(units);
        tum5000.at<std::uint16_t>(v, u) = std::uint16_t(units * 5);
      }
    }
    const std::string colour_name = std::string("rgb/") + stamp + ".jpg";
    const std::string depth_name = std::string("depth/") + stamp + ".png";
    ASSERT_TRUE(cv::imwrite((native / colour_name).string(), bgr));
    fs::copy_file(native / colour_name, tum / colour_name);
    ASSERT_TRUE(cv::imwrite((native / depth_name).string(), mm));
    ASSERT_TRUE(cv::imwrite((tum / depth_name).string(), tum5000));
    const Eigen::Isometry3d T = *frame.T_world_cam_gt;
    const Eigen::Quaterniond q(T.rotation());
    char pose[256];
    std::snprintf(pose, sizeof pose, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", stamp,
                  T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(),
                  q.z(), q.w());
    for (auto* list : {&rgb_native, &rgb_tum}) *list << stamp << ' ' << colour_name << '\n';
    for (auto* list : {&depth_native, &depth_tum}) *list << stamp << ' ' << depth_name << '\n';
    for (auto* list : {&gt_native, &gt_tum}) *list << pose;
  }
}

double ate_of_run(const std::string& source, const fs::path& out, const fs::path& dir) {
  const std::vector<std::string> args = {
      "run", "--source", source, "--profiles", "none", "--gate", "every", "--battery", "fixed:1",
      "--quiet", "--no-plot", "--set", "volume_resolution=128", "--set", "compute_size_ratio=2",
      "-o", out.string()};
  const int code = test::wait_exit(test::spawn_program(kProgram, args, dir));
  EXPECT_EQ(code, 0) << source << ": " << slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  if (summary["accuracy"].is_null()) return std::nan("");  // e.g. no pose at all
  return summary["accuracy"]["ate_rmse_m"].get<double>();
}

TEST(RunCalibration, MillimetreFolderWithItsCalibrationMatchesTheTumConversion) {
  const fs::path dir = test::scratch_dir("calibration");
  const fs::path native = dir / "native", tum = dir / "tum";
  write_folders(native, tum, 30);

  const double ate_native = ate_of_run(
      "tum:" + native.string() + "?calibration=" + (native / "calibration.txt").string(),
      dir / "out-native", dir);
  const double ate_keys = ate_of_run(
      native.string() + "?fx=585&fy=585&cx=320&cy=240&depth_scale=1000", dir / "out-keys", dir);
  const double ate_tum =
      ate_of_run("tum:" + tum.string() + "?fx=585&fy=585&cx=320&cy=240", dir / "out-tum", dir);
  // Read as if it were TUM (525 px, 5000 units per metre): depth 5x too short, wrong focal length.
  const double ate_wrong = ate_of_run("tum:" + native.string(), dir / "out-wrong", dir);
  std::printf("ATE: native %.6f m, keys %.6f m, TUM conversion %.6f m, read as TUM %.6f m\n",
              ate_native, ate_keys, ate_tum, ate_wrong);
  EXPECT_LT(ate_native, 0.02);
  EXPECT_NEAR(ate_native, ate_tum, 1e-4);
  EXPECT_NEAR(ate_keys, ate_tum, 1e-4);
  EXPECT_FALSE(std::abs(ate_wrong - ate_tum) <= 1e-3) << "the calibration made no difference";
}

TEST(RunCalibration, BadCalibrationIsNamed) {
  const fs::path dir = test::scratch_dir("bad-calibration");
  std::ofstream(dir / "calib.txt") << "# fx fy cx cy\n585 nan 320 240\n";
  fs::create_directories(dir / "seq");
  const auto error_of = [&](const std::string& source) {
    const std::vector<std::string> args = {"run", "--source", source, "--quiet"};
    EXPECT_NE(test::wait_exit(test::spawn_program(kProgram, args, dir)), 0) << source;
    return slurp(dir / "stderr.txt");
  };
  const std::string seq = "tum:" + (dir / "seq").string();
  EXPECT_NE(error_of(seq + "?calibration=" + (dir / "calib.txt").string()).find("calib.txt:2: fy 'nan'"),
            std::string::npos);
  EXPECT_NE(error_of(seq + "?fx=585&fy=585&cx=320").find("key 'cy' missing"), std::string::npos);
  EXPECT_NE(error_of(seq + "?fx=-585&fy=585&cx=320&cy=240").find("key 'fx' '-585': expected a number > 0"),
            std::string::npos);
  EXPECT_NE(error_of(seq + "?depth_scale=0").find("key 'depth_scale' '0'"), std::string::npos);
  EXPECT_NE(error_of(seq + "?calibration=" + (dir / "none.txt").string()).find("cannot open"),
            std::string::npos);
}

}  // namespace
