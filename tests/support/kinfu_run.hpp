// Running the built-in pipeline over a recorded sequence, for kinfu tests and bench_kinfu.
//
// Frames are read once into memory (intensity + depth, no colour) so that a run times only the
// pipeline; ATE is computed with slamadapt::slam::compute_ate (TUM's evaluate_ate.py rule).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/pipeline.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::test {

/// Reads up to `max_frames` frames of `uri` (all when <= 0) into memory.
inline std::vector<slamadapt::Frame> load_frames(const std::string& uri, std::int64_t max_frames) {
  runtime::SourceOptions options;
  options.load_colour = false;
  if (max_frames > 0) options.max_frames = max_frames;
  auto source = runtime::open_source(uri, options);
  std::vector<slamadapt::Frame> frames;
  slamadapt::Frame frame;
  for (;;) {
    const auto pulled = source->next(frame);
    if (pulled.status == runtime::PullStatus::kEnd) break;
    if (pulled.status == runtime::PullStatus::kFailed) {
      throw std::runtime_error("source " + uri + " failed: " + pulled.reason);
    }
    if (pulled.status == runtime::PullStatus::kFrame) frames.push_back(frame);
  }
  return frames;
}

/// 2x2 block average of intensity and depth (valid depths only), intrinsics scaled: a 320x240
/// input made from a 640x480 frame.
inline slamadapt::Frame half_size(const slamadapt::Frame& in) {
  slamadapt::Frame out;
  out.t_s = in.t_s;
  out.index = in.index;
  out.T_world_cam_gt = in.T_world_cam_gt;
  out.intrinsics = in.intrinsics.scaled(0.5);
  const int w = in.width() / 2, h = in.height() / 2;
  out.intensity.resize(w, h);
  out.depth_m.resize(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int grey = 0, n = 0;
      float depth = 0.0f;
      for (int d = 0; d < 4; ++d) {
        const int xx = 2 * x + (d & 1), yy = 2 * y + (d >> 1);
        grey += in.intensity(xx, yy);
        const float z = in.depth_m(xx, yy);
        if (slamadapt::valid_depth(z)) {
          depth += z;
          ++n;
        }
      }
      out.intensity(x, y) = std::uint8_t((grey + 2) / 4);
      out.depth_m(x, y) = n > 0 ? depth / float(n) : 0.0f;
    }
  }
  return out;
}

struct SequenceRun {
  slam::Trajectory estimate;
  slam::Trajectory ground_truth;
  std::vector<double> process_ms;  ///< per frame, the process() call
  int ok = 0, degraded = 0, lost = 0, restarts = 0;
  double ate_rmse_m = -1.0;  ///< -1 when no ground truth
  [[nodiscard]] double mean_ms() const {
    return process_ms.empty() ? 0.0
                              : std::accumulate(process_ms.begin(), process_ms.end(), 0.0) /
                                    double(process_ms.size());
  }
  [[nodiscard]] double fps() const { return mean_ms() > 0.0 ? 1000.0 / mean_ms() : 0.0; }
};

/// Starts `pipeline` with `params` at the first frame's ground-truth pose (identity without one)
/// and runs every frame.
inline SequenceRun run_sequence(slam::Pipeline& pipeline, const slam::ParamSet& params,
                                const std::vector<slamadapt::Frame>& frames) {
  SequenceRun run;
  if (frames.empty()) return run;
  const bool verbose = std::getenv("SLAMADAPT_KINFU_VERBOSE") != nullptr;
  pipeline.start(params, frames.front().T_world_cam_gt.value_or(Eigen::Isometry3d::Identity()));
  for (const auto& frame : frames) {
    const auto t0 = std::chrono::steady_clock::now();
    const slam::TrackResult r = pipeline.process(frame);
    run.process_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    run.estimate.push_back(slam::StampedPose::from_isometry(frame.t_s, r.T_world_cam));
    if (frame.T_world_cam_gt) {
      run.ground_truth.push_back(slam::StampedPose::from_isometry(frame.t_s, *frame.T_world_cam_gt));
    }
    run.ok += r.status == slam::TrackingStatus::kOk ? 1 : 0;
    run.degraded += r.status == slam::TrackingStatus::kDegraded ? 1 : 0;
    run.lost += r.status == slam::TrackingStatus::kLost ? 1 : 0;
    run.restarts += r.map_restarted ? 1 : 0;
    if (verbose) {
      double inliers = 0.0, coverage = 0.0;
      if (const auto* kinfu = dynamic_cast<const slam::KinfuPipeline*>(&pipeline)) {
        const auto stats = kinfu->stats();
        inliers = stats.last_inlier_ratio;
        coverage = stats.last_model_coverage;
      }
      const double err =
          frame.T_world_cam_gt
              ? (frame.T_world_cam_gt->translation() - r.T_world_cam.translation()).norm()
              : -1.0;
      const auto& tm = r.timings;
      std::fprintf(stderr,
                   "frame %lld status=%d inl=%.3f cov=%.3f err=%.3f %.1fms (pre %.1f track %.1f "
                   "fuse %.1f ray %.1f) %s\n",
                   static_cast<long long>(frame.index), static_cast<int>(r.status), inliers,
                   coverage, err, tm.total_ms, tm.preprocess_ms, tm.track_ms, tm.integrate_ms,
                   tm.raycast_ms, r.note.c_str());
    }
  }
  if (run.ground_truth.size() >= 3) {
    run.ate_rmse_m = slam::compute_ate(run.ground_truth, run.estimate).translation_m.rmse;
  }
  return run;
}

}  // namespace slamadapt::test
