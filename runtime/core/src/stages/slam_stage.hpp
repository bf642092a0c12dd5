// Internal: the SLAM stage. Owns the pipeline, the queue of kept frames, the SLAM thread that
// processes them (applying profile switches at frame boundaries) and the watchdog that reports a
// process() call that does not return. Faults follow RuntimeOptions::on_slam_fault: restart the
// pipeline at the last good pose, or ask the runtime to stop (the `stop_run` callback).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "event_sink.hpp"
#include "frame_pool.hpp"
#include "latency_histogram.hpp"
#include "profile_table.hpp"
#include "slam_mailbox.hpp"
#include "slamadapt/runtime/core/queue.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/policies/tracking_guard.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::runtime::detail {

class SlamStage {
 public:
  SlamStage(const RuntimeOptions& options, std::unique_ptr<slam::Pipeline> pipeline,
            const ProfileTable& profiles, FramePool& pool, EventSink& sink, SlamMailbox& mailbox,
            std::function<void(std::string)> stop_run);
  SlamStage(const SlamStage&) = delete;
  SlamStage& operator=(const SlamStage&) = delete;
  ~SlamStage();

  void start();
  /// No more frames: the SLAM thread drains the queue, then both threads are joined.
  void finish();

  /// Hands a kept frame over (gate thread). Full queue: drops the oldest (live) or waits; a frame
  /// that will never be processed is reported and its slot released.
  void enqueue(SlamEntry&& entry);

  /// Queue fill fraction in [0, 1] (the gate's backlog input).
  [[nodiscard]] double backlog() const;
  [[nodiscard]] std::size_t queue_depth() const { return queue_.size(); }
  [[nodiscard]] std::size_t queue_capacity() const { return queue_.capacity(); }
  [[nodiscard]] const std::string& pipeline_name() const { return pipeline_name_; }
  /// After stop(): the pipeline's map as PLY (throws std::logic_error while the thread runs).
  void export_map(const std::string& ply_path) const;

  // After finish():
  [[nodiscard]] std::uint64_t restarts() const { return restarts_; }
  [[nodiscard]] const std::vector<std::uint64_t>& frames_per_profile() const {
    return frames_per_profile_;
  }
  [[nodiscard]] LatencyStats slam_ms() const { return slam_hist_->stats(); }
  [[nodiscard]] LatencyStats slam_cpu_ms() const { return slam_cpu_hist_->stats(); }
  [[nodiscard]] LatencyStats pose_latency_ms() const { return pose_hist_->stats(); }

 private:
  void slam_loop();
  /// One process() call as the watchdog saw it.
  struct Call {
    slam::TrackResult result;
    std::string error;     ///< what it threw ("" when it returned)
    bool stalled = false;  ///< the watchdog reported it
    std::int64_t t0 = 0, t1 = 0;
    double cpu_ms = 0.0;
  };
  void process_one(const SlamEntry& entry);
  Call watched_process(const SlamEntry& entry, const Frame& frame);
  void account(const SlamEntry& entry, const Frame& frame, const Call& c, std::uint32_t current,
               FramePose& p);
  bool prepare_pipeline(const SlamEntry& entry);
  void fault(const std::string& what, const SlamEntry& entry);
  void watchdog_loop();
  void stop_run(std::string why);
  void report_tracking_change(const FramePose& p);

  const RuntimeOptions& options_;
  std::unique_ptr<slam::Pipeline> pipeline_;
  const std::string pipeline_name_;
  const ProfileTable& profiles_;
  FramePool& pool_;
  EventSink& sink_;
  std::function<void(std::string)> stop_run_;
  BoundedQueue<SlamEntry> queue_;
  SlamMailbox& mailbox_;  ///< what the gate is told (reports, energy, reset, stall, stop)
  std::thread slam_thread_, watchdog_thread_;

  // SLAM thread only.
  bool started_ = false;
  std::atomic<std::uint32_t> current_profile_{0};  // read by the watchdog for its events
  Eigen::Isometry3d last_good_pose_ = Eigen::Isometry3d::Identity();
  bool tracking_lost_ = false;       ///< SLAM thread: the last processed frame was lost
  std::uint64_t frames_lost_in_a_row_ = 0;
  std::uint64_t restarts_ = 0;
  std::vector<std::uint64_t> frames_per_profile_;
  std::unique_ptr<LatencyHistogram> slam_hist_, pose_hist_;
  std::unique_ptr<LatencyHistogram> slam_cpu_hist_ = std::make_unique<LatencyHistogram>();

  // SLAM thread <-> watchdog.
  std::mutex watchdog_mutex_;
  std::condition_variable watchdog_cv_;
  bool watchdog_stop_ = false;
  std::uint64_t call_id_ = 0;
  std::uint64_t busy_call_ = 0;
  std::uint64_t stalled_call_ = 0;
  std::int64_t busy_since_ns_ = 0;
  std::int64_t busy_index_ = -1;
};

}  // namespace slamadapt::runtime::detail
