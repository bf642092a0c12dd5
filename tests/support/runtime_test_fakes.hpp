// Test doubles for the runtime's tests: a scripted SLAM pipeline (the edge where faults are
// injected: throw, stall, NaN pose, slowness), a quiet pipeline that only returns poses, and a generator of
// small RGB-D frames whose intensity divergence is controlled exactly.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "slamadapt/base/frame.hpp"
#include "slamadapt/slam/params.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::test {

/// What the scripted pipeline saw, shared with the test (the pipeline itself is owned by the
/// runtime).
struct PipelineLog {
  std::mutex mutex;
  std::vector<std::int64_t> processed;   ///< frame indices in process() order
  std::vector<std::string> calls;        ///< "start", "process", "apply:<quality>" in order
  std::vector<std::thread::id> threads;  ///< thread of every call
  std::atomic<int> starts{0};
};

struct PipelineScript {
  std::int64_t throw_on_index = -1;  ///< process() throws on this frame index
  std::int64_t stall_on_index = -1;  ///< process() sleeps stall_ms on this frame index
  int stall_ms = 0;
  std::int64_t nan_pose_on_index = -1;  ///< process() returns a NaN pose on this frame index
  int sleep_ms = 0;                  ///< every process() call takes at least this long
  bool throw_on_start_after_first = false;
};

class ScriptedPipeline final : public slam::Pipeline {
 public:
  ScriptedPipeline(PipelineScript script, std::shared_ptr<PipelineLog> log)
      : script_(script), log_(std::move(log)) {
    params_ = slam::default_params(describe_params());
  }
  std::string name() const override { return "scripted"; }
  std::vector<slam::ParamDescription> describe_params() const override {
    slam::ParamDescription q;
    q.name = "quality";
    q.type = slam::ParamType::kInt;
    q.min = 1;
    q.max = 3;
    q.default_value = std::int64_t{1};
    q.apply = slam::ApplyMode::kLive;
    q.doc = "test parameter";
    return {q};
  }
  void start(const slam::ParamSet& params, const Eigen::Isometry3d& T) override {
    if (script_.throw_on_start_after_first && log_->starts.load() > 0) {
      throw std::runtime_error("scripted start failure");
    }
    params_ = slam::merge_params(describe_params(), params_, params);
    pose_ = T;
    log_->starts.fetch_add(1);
    record("start");
  }
  slam::TrackResult process(const slamadapt::Frame& frame) override {
    record("process");
    {
      std::lock_guard lock(log_->mutex);
      log_->processed.push_back(frame.index);
    }
    if (frame.index == script_.throw_on_index) throw std::runtime_error("scripted failure");
    if (frame.index == script_.stall_on_index) {
      std::this_thread::sleep_for(std::chrono::milliseconds(script_.stall_ms));
    }
    if (script_.sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(script_.sleep_ms));
    slam::TrackResult r;
    r.T_world_cam = frame.T_world_cam_gt ? *frame.T_world_cam_gt : pose_;
    if (frame.index == script_.nan_pose_on_index) {
      r.T_world_cam.translation().x() = std::numeric_limits<double>::quiet_NaN();
    }
    r.integrated = true;
    return r;
  }
  slam::ApplyResult apply_params(const slam::ParamSet& params) override {
    params_ = slam::merge_params(describe_params(), params_, params);
    record("apply:" + slam::to_string(params_.at("quality")));
    return {};
  }
  slam::ParamSet params() const override { return params_; }
  double render(const Eigen::Isometry3d&, const slamadapt::Intrinsics&, slamadapt::IntensityImage&,
                slamadapt::DepthImage&) const override {
    return 0.0;
  }
  void export_map(const std::string&) const override {}

 private:
  void record(const std::string& what) {
    std::lock_guard lock(log_->mutex);
    log_->calls.push_back(what);
    log_->threads.push_back(std::this_thread::get_id());
  }
  PipelineScript script_;
  std::shared_ptr<PipelineLog> log_;
  slam::ParamSet params_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

/// Frames of a two-level image (half the pixels at grey 100, half at 150) with a plane at 2 m.
/// `moved` in [0, 1] is the fraction of the 100-pixels raised to 101: the intensity divergence
/// between two such frames depends only on their `moved` values, so tests control it exactly:
/// consecutive frames that differ by 0.01 are nearly identical, while the divergence from an
/// older reference grows with the accumulated difference. `jump` adds a brightness step.
inline void fill_frame(slamadapt::Frame& f, std::int64_t index, double t_s, double moved,
                       int jump = 0, int width = 160, int height = 120) {
  f.t_s = t_s;
  f.index = index;
  f.intensity.resize(width, height);
  f.depth_m.resize(width, height);
  f.intrinsics = slamadapt::Intrinsics{}.scaled(double(width) / 640.0);
  const std::size_t n = f.intensity.size();
  const auto threshold = static_cast<std::size_t>(moved * double(n / 2));
  std::size_t low_seen = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // A fixed pseudo-random layout of the two levels.
    const std::uint32_t h = static_cast<std::uint32_t>(i) * 2654435761u;
    const bool low = (h >> 16) & 1u;
    int v = low ? 100 : 150;
    if (low) {
      if (low_seen < threshold) v = 101;
      ++low_seen;
    }
    f.intensity.pixels[i] = static_cast<std::uint8_t>(std::clamp(v + jump, 0, 255));
    f.depth_m.pixels[i] = 2.0f;
  }
  f.T_world_cam_gt = Eigen::Isometry3d::Identity();
  f.T_world_cam_gt->translation().x() = 0.01 * double(index);
}

/// A pipeline that returns at once and allocates nothing in process(): the frame's ground-truth
/// pose, else the start pose. For measuring the runtime alone (allocation tests, benchmarks).
/// Describes one parameter, `quality` (int 1..3), for profiles to set.
class QuietPipeline final : public slam::Pipeline {
 public:
  std::string name() const override { return "quiet"; }
  std::vector<slam::ParamDescription> describe_params() const override {
    slam::ParamDescription q;
    q.name = "quality";
    q.type = slam::ParamType::kInt;
    q.min = 1;
    q.max = 3;
    q.default_value = std::int64_t{1};
    return {q};
  }
  void start(const slam::ParamSet&, const Eigen::Isometry3d& T) override { pose_ = T; }
  slam::TrackResult process(const slamadapt::Frame& frame) override {
    slam::TrackResult r;
    r.T_world_cam = frame.T_world_cam_gt ? *frame.T_world_cam_gt : pose_;
    return r;
  }
  slam::ApplyResult apply_params(const slam::ParamSet&) override { return {}; }
  slam::ParamSet params() const override { return {}; }
  double render(const Eigen::Isometry3d&, const slamadapt::Intrinsics&, slamadapt::IntensityImage&,
                slamadapt::DepthImage&) const override {
    return 0.0;
  }
  void export_map(const std::string&) const override {}

 private:
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

}  // namespace slamadapt::test
