// Built-in SLAM (kinfu) on TUM fr1_rpy: accuracy (ATE) and speed of parameter configurations, and
// OpenCV's frame-to-frame RGB-D ICP odometry (cv::rgbd) on the same frames in the same run.
//
//   build/release/tests/bench_kinfu                       # every configuration
//   build/release/tests/bench_kinfu --benchmark_filter=default
//   SLAMADAPT_KINFU_PARAMS="mu=0.03,volume_resolution=192" bench_kinfu --benchmark_filter=custom
//   SLAMADAPT_KINFU_FRAMES=100 bench_kinfu               # fewer frames
//   SLAMADAPT_KINFU_SOURCE_OPTIONS="intrinsics=fr1&undistort=1" bench_kinfu   # source options
//   SLAMADAPT_KINFU_SOURCE="synthetic:handheld" bench_kinfu --benchmark_filter=kinfu/  # other data
// Each benchmark runs the whole sequence once; counters: ate_m (RMSE, TUM's rule), fps and
// ms_per_frame (process() calls, mean), lost/degraded frames, map restarts. See docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/rgbd.hpp>
#include <sstream>

#include "kinfu_run.hpp"
#include "slamadapt/runtime/lab/map_score.hpp"
#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "slamadapt/slam/params.hpp"
#include "test_data.hpp"

namespace {

using slamadapt::Frame;
namespace runtime = slamadapt::runtime;
namespace slam = slamadapt::slam;
namespace test = slamadapt::test;

std::int64_t frame_limit() {
  const char* env = std::getenv("SLAMADAPT_KINFU_FRAMES");
  return env != nullptr ? std::atoll(env) : 0;
}

std::string source_uri() {
  if (const char* uri = std::getenv("SLAMADAPT_KINFU_SOURCE")) return uri;
  std::string uri = "tum:" + test::data_path("tum_fr1_rpy").string();
  if (const char* options = std::getenv("SLAMADAPT_KINFU_SOURCE_OPTIONS")) {
    uri += std::string("?") + options;
  }
  return uri;
}

const std::vector<Frame>& frames_full() {
  static const std::vector<Frame> frames = test::load_frames(source_uri(), frame_limit());
  return frames;
}

const std::vector<Frame>& frames_half() {
  static const std::vector<Frame> frames = [] {
    std::vector<Frame> out;
    for (const auto& f : frames_full()) out.push_back(test::half_size(f));
    return out;
  }();
  return frames;
}

slam::ParamSet parse_set(const std::string& text) {
  const auto descriptions = slam::kinfu_param_descriptions();
  slam::ParamSet set;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    set.insert(slam::parse_param_assignment(descriptions, item));
  }
  return set;
}

void report(benchmark::State& state, const test::SequenceRun& run) {
  state.counters["ate_m"] = run.ate_rmse_m;
  state.counters["fps"] = run.fps();
  state.counters["ms_per_frame"] = run.mean_ms();
  state.counters["lost"] = run.lost;
  state.counters["degraded"] = run.degraded;
  state.counters["restarts"] = run.restarts;
}

/// Runs kinfu with `params` on 640x480 frames (the pipeline downsamples by compute_size_ratio).
void BM_Kinfu(benchmark::State& state, const std::string& params_text) {
  const auto& frames = frames_full();
  const slam::ParamSet params = parse_set(params_text);
  auto pipeline = slam::make_pipeline("kinfu");
  test::SequenceRun run;
  for (auto _ : state) run = test::run_sequence(*pipeline, params, frames);
  report(state, run);
  state.SetLabel(params_text.empty() ? "defaults" : params_text);
}

enum class CvMethod { kIcp, kRgbdIcp };

/// OpenCV frame-to-frame odometry: T_world_cur = T_world_prev * Rt(cur -> prev), as OpenCV's
/// odometry_evaluation sample. A failed estimate keeps the previous pose (counted as lost).
void BM_OpenCvOdometry(benchmark::State& state, CvMethod method, bool half) {
  const auto& frames = half ? frames_half() : frames_full();
  test::SequenceRun run;
  for (auto _ : state) {
    run = {};
    const auto& k = frames.front().intrinsics;
    const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    cv::Ptr<cv::rgbd::Odometry> odometry;
    if (method == CvMethod::kIcp) {
      odometry = cv::makePtr<cv::rgbd::ICPOdometry>(K);
    } else {
      odometry = cv::makePtr<cv::rgbd::RgbdICPOdometry>(K);
    }
    cv::Ptr<cv::rgbd::OdometryFrame> prev, cur;
    Eigen::Isometry3d T_world_cam =
        frames.front().T_world_cam_gt.value_or(Eigen::Isometry3d::Identity());
    for (const auto& f : frames) {
      const auto t0 = std::chrono::steady_clock::now();
      cv::Mat grey(f.height(), f.width(), CV_8UC1, const_cast<std::uint8_t*>(f.intensity.data()));
      cv::Mat depth(f.height(), f.width(), CV_32FC1, const_cast<float*>(f.depth_m.data()));
      cv::Mat depth_clean = depth.clone();
      cv::patchNaNs(depth_clean, 0.0);
      cur = cv::makePtr<cv::rgbd::OdometryFrame>(grey.clone(), depth_clean);
      if (prev) {
        cv::Mat Rt;
        if (odometry->compute(cur, prev, Rt)) {
          Eigen::Matrix4d M;
          for (int r = 0; r < 4; ++r) {
            for (int c = 0; c < 4; ++c) M(r, c) = Rt.at<double>(r, c);
          }
          Eigen::Isometry3d T_prev_cur(M);
          T_world_cam = T_world_cam * T_prev_cur;
          ++run.ok;
        } else {
          ++run.lost;
        }
      } else {
        ++run.ok;
      }
      prev = cur;
      run.process_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
              .count());
      run.estimate.push_back(slam::StampedPose::from_isometry(f.t_s, T_world_cam));
      if (f.T_world_cam_gt) {
        run.ground_truth.push_back(slam::StampedPose::from_isometry(f.t_s, *f.T_world_cam_gt));
      }
    }
    run.ate_rmse_m = slam::compute_ate(run.ground_truth, run.estimate).translation_m.rmse;
  }
  report(state, run);
}

/// kinfu with default parameters on a synthetic sequence (320x240, sensor noise on, seed 1): ATE,
/// and the map's RER and RCM against the exact surface the camera saw (runtime/map_score.hpp).
void BM_KinfuSynthetic(benchmark::State& state, runtime::SyntheticPreset preset) {
  const std::string name(runtime::to_string(preset));
  const auto frames = test::load_frames("synthetic:" + name, frame_limit());
  const runtime::SyntheticScene scene = runtime::SyntheticScene::generate(preset, 1);
  auto pipeline = slam::make_pipeline("kinfu");
  test::SequenceRun run;
  for (auto _ : state) run = test::run_sequence(*pipeline, {}, frames);
  report(state, run);
  const runtime::MapScore score = runtime::score_map(*pipeline, scene, run.ground_truth);
  state.counters["rer_mean_m"] = score.rer_mean_m;
  state.counters["rcm"] = score.rcm;
  state.counters["map_points"] = double(score.map_points);
  state.SetLabel("synthetic:" + name + ", " + std::to_string(frames.size()) + " frames");
}

/// The sweep: each line changes one thing from the default (see docs/BENCHMARKS.md).
const std::vector<std::pair<std::string, std::string>>& configurations() {
  static const std::vector<std::pair<std::string, std::string>> configs = {
      {"default", ""},
      {"fastest", "compute_size_ratio=4,volume_resolution=128,icp_iterations_l0=4,"
                  "icp_iterations_l1=3,icp_iterations_l2=3,bilateral_filter=false"},
      {"fast_320x240", "volume_resolution=128,icp_iterations_l0=4,icp_iterations_l1=3,"
                       "icp_iterations_l2=3,bilateral_filter=false,photometric=false"},
      {"ratio1", "compute_size_ratio=1"},
      {"ratio4", "compute_size_ratio=4"},
      {"ratio8", "compute_size_ratio=8"},
      {"vol128", "volume_resolution=128"},
      {"vol384", "volume_resolution=384"},
      {"mu0.02", "mu=0.02"},
      {"mu0.08", "mu=0.08"},
      {"iter_421", "icp_iterations_l0=4,icp_iterations_l1=2,icp_iterations_l2=1"},
      {"iter_20_10_8", "icp_iterations_l0=20,icp_iterations_l1=10,icp_iterations_l2=8"},
      {"icp_thr_1e-3", "icp_threshold=0.001"},
      {"track_rate2", "tracking_rate=2"},
      {"integ_rate2", "integration_rate=2"},
      {"integ_rate4", "integration_rate=4"},
      {"cutoff2", "depth_cutoff=2.0"},
      {"no_photometric", "photometric=false"},
      {"rgb_weight1", "icp_rgb_weight=1"},
      {"rgb_weight100", "icp_rgb_weight=100"},
      {"no_volume_shift", "volume_shift=false"},
      {"no_bilateral", "bilateral_filter=false"},
      {"threads1", "threads=1"},
  };
  return configs;
}

}  // namespace

int main(int argc, char** argv) {
  if (!std::filesystem::exists(test::data_path("tum_fr1_rpy"))) {
    std::cerr << "bench_kinfu: data missing: " << test::data_path("tum_fr1_rpy")
              << " (set SLAMADAPT_DATA_DIR)\n";
    return 1;
  }
  for (const auto& [name, params] : configurations()) {
    benchmark::RegisterBenchmark(("kinfu/" + name).c_str(), BM_Kinfu, params)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond);
  }
  if (const char* custom = std::getenv("SLAMADAPT_KINFU_PARAMS")) {
    benchmark::RegisterBenchmark("kinfu/custom", BM_Kinfu, std::string(custom))
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond);
  }
  for (const auto preset : {runtime::SyntheticPreset::kHandheld, runtime::SyntheticPreset::kDrone}) {
    benchmark::RegisterBenchmark(("kinfu_synthetic/" + std::string(runtime::to_string(preset))).c_str(),
                                 BM_KinfuSynthetic, preset)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("opencv/ICPOdometry/640x480", BM_OpenCvOdometry, CvMethod::kIcp,
                               false)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("opencv/RgbdICPOdometry/640x480", BM_OpenCvOdometry,
                               CvMethod::kRgbdIcp, false)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("opencv/ICPOdometry/320x240", BM_OpenCvOdometry, CvMethod::kIcp,
                               true)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("opencv/RgbdICPOdometry/320x240", BM_OpenCvOdometry,
                               CvMethod::kRgbdIcp, true)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
