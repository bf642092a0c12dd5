#include "slam_stage.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <stdexcept>

#include "slamadapt/base/threads.hpp"
#include "slamadapt/policies/battery.hpp"

namespace slamadapt::runtime::detail {
namespace {

PoseStatus to_pose_status(slam::TrackingStatus s) {
  switch (s) {
    case slam::TrackingStatus::kOk: return PoseStatus::kOk;
    case slam::TrackingStatus::kDegraded: return PoseStatus::kDegraded;
    case slam::TrackingStatus::kLost: return PoseStatus::kLost;
  }
  return PoseStatus::kLost;
}

}  // namespace

SlamStage::SlamStage(const RuntimeOptions& options, std::unique_ptr<slam::Pipeline> pipeline,
                     const ProfileTable& profiles, FramePool& pool, EventSink& sink,
                     SlamMailbox& mailbox, std::function<void(std::string)> stop_run)
    : options_(options),
      pipeline_(std::move(pipeline)),
      pipeline_name_(pipeline_->name()),
      profiles_(profiles),
      pool_(pool),
      sink_(sink),
      stop_run_(std::move(stop_run)),
      queue_(options.slam_queue_capacity),
      mailbox_(mailbox),
      frames_per_profile_(profiles.size(), 0),
      slam_hist_(std::make_unique<LatencyHistogram>()),
      pose_hist_(std::make_unique<LatencyHistogram>()) {}

SlamStage::~SlamStage() { finish(); }

void SlamStage::start() {
  // Pinning is checked by RuntimeOptions::validate; the pipeline's workers follow the SLAM
  // thread's CPUs (slam::Pipeline's contract).
  watchdog_thread_ = std::thread([this] {
    name_this_thread("sa-watchdog");
    (void)pin_this_thread(options_.cpu_affinity.slam);
    watchdog_loop();
  });
  slam_thread_ = std::thread([this] {
    name_this_thread("sa-slam");
    (void)pin_this_thread(options_.cpu_affinity.slam);
    slam_loop();
  });
}

void SlamStage::finish() {
  queue_.close();
  if (slam_thread_.joinable()) slam_thread_.join();  // drains the queue
  {
    std::lock_guard lock(watchdog_mutex_);
    watchdog_stop_ = true;
  }
  watchdog_cv_.notify_all();
  if (watchdog_thread_.joinable()) watchdog_thread_.join();
}

void SlamStage::enqueue(SlamEntry&& entry) {
  SlamEntry dropped;
  const PushStatus st = options_.block_when_full ? queue_.push_wait(std::move(entry))
                                                 : queue_.push_drop_oldest(std::move(entry), dropped);
  if (st == PushStatus::kClosed) {
    sink_.post_unprocessed(entry, DecisionReason::kRuntimeStopped, profiles_.names[entry.profile]);
    pool_.release(entry.slot);
  } else if (st == PushStatus::kDroppedOldest) {
    sink_.post_unprocessed(dropped, DecisionReason::kSlamQueueFull, profiles_.names[dropped.profile]);
    pool_.release(dropped.slot);
  }
}

double SlamStage::backlog() const {
  return static_cast<double>(queue_.size()) / static_cast<double>(queue_.capacity());
}

void SlamStage::slam_loop() {
  SlamEntry entry;
  while (queue_.pop(entry) == PopStatus::kValue) {
    if (mailbox_.run_stopped()) {
      sink_.post_unprocessed(entry, DecisionReason::kRuntimeStopped, profiles_.names[entry.profile]);
    } else {
      process_one(entry);
    }
    pool_.release(entry.slot);
  }
}

void SlamStage::stop_run(std::string why) {
  mailbox_.set_run_stopped();
  stop_run_(std::move(why));
}

void SlamStage::fault(const std::string& what, const SlamEntry& entry) {
  sink_.counters().slam_failures.fetch_add(1);
  const std::uint32_t current = current_profile_.load();
  {
    AdaptationEvent e;
    e.kind = EventKind::kSlamFault;
    e.t_s = entry.t_s;
    e.frame_index = entry.index;
    e.from_profile = profiles_.names[current];
    e.reason = what;
    sink_.post_event(std::move(e));
  }
  if (options_.on_slam_fault == FaultPolicy::kStop) {
    stop_run(what + " (on_slam_fault = stop)");
    return;
  }
  if (restarts_ >= static_cast<std::uint64_t>(options_.max_pipeline_restarts)) {
    stop_run(what + " (after " + std::to_string(restarts_) + " pipeline restarts: giving up)");
    return;
  }
  try {
    pipeline_->start(profiles_.profiles[current].params, last_good_pose_);
  } catch (const std::exception& ex) {
    stop_run(what + "; restarting the pipeline failed: " + ex.what());
    return;
  }
  ++restarts_;
  mailbox_.request_reset();
  AdaptationEvent e;
  e.kind = EventKind::kPipelineRestarted;
  e.t_s = entry.t_s;
  e.frame_index = entry.index;
  e.from_profile = profiles_.names[current];
  e.reason = "restarted at the last good pose after: " + what;
  sink_.post_event(std::move(e));
}

// Starts the pipeline on the first frame, or applies the profile the gate asked for. False when
// the run cannot go on (the frame was reported).
bool SlamStage::prepare_pipeline(const SlamEntry& entry) {
  const Frame& frame = pool_[entry.slot];
  if (!started_) {
    last_good_pose_ = (options_.start_at_ground_truth && frame.T_world_cam_gt)
                          ? *frame.T_world_cam_gt
                          : Eigen::Isometry3d::Identity();
    current_profile_ = entry.profile;
    try {
      pipeline_->start(profiles_.profiles[entry.profile].params, last_good_pose_);
    } catch (const std::exception& ex) {
      stop_run(std::string("Pipeline::start failed: ") + ex.what());
      sink_.post_unprocessed(entry, DecisionReason::kRuntimeStopped, profiles_.names[entry.profile]);
      return false;
    }
    started_ = true;
  } else if (entry.profile != current_profile_.load()) {
    try {
      (void)pipeline_->apply_params(profiles_.profiles[entry.profile].params);
      current_profile_ = entry.profile;
    } catch (const std::exception& ex) {
      AdaptationEvent e;
      e.kind = EventKind::kSlamFault;
      e.t_s = entry.t_s;
      e.frame_index = entry.index;
      e.from_profile = profiles_.names[current_profile_.load()];
      e.to_profile = profiles_.names[entry.profile];
      e.reason = std::string("apply_params failed; staying on the previous profile: ") + ex.what();
      sink_.post_event(std::move(e));
    }
  }
  return true;
}

// The pipeline's process() under the watchdog's eye: its result, or the error it threw; `stalled`
// when the watchdog reported the call.
SlamStage::Call SlamStage::watched_process(const SlamEntry& entry, const Frame& frame) {
  Call c;
  std::uint64_t call = 0;
  c.t0 = steady_ns();
  {
    std::lock_guard lock(watchdog_mutex_);
    call = ++call_id_;
    busy_call_ = call;
    busy_since_ns_ = c.t0;
    busy_index_ = entry.index;
  }
  const double cpu0_ms = thread_cpu_ms();
  try {
    c.result = pipeline_->process(frame);
  } catch (const std::exception& ex) {
    c.error = std::string("Pipeline::process threw: ") + ex.what();
  } catch (...) {
    c.error = "Pipeline::process threw a non-standard exception";
  }
  c.t1 = steady_ns();
  c.cpu_ms = thread_cpu_ms() - cpu0_ms;
  {
    std::lock_guard lock(watchdog_mutex_);
    busy_call_ = 0;
    c.stalled = stalled_call_ == call;
  }
  mailbox_.set_stalled(false);
  return c;
}

// The pose notice's timing and energy columns; the energy is charged to the battery (mailbox).
void SlamStage::account(const SlamEntry& entry, const Frame& frame, const Call& c,
                        std::uint32_t current, FramePose& p) {
  p.t_s = frame.t_s;
  p.index = frame.index;
  p.sequence = entry.sequence;
  p.profile = profiles_.names[current];
  p.slam_ms = ms_between(c.t0, c.t1);
  p.slam_cpu_ms = c.cpu_ms;
  p.pose_latency_ms = ms_between(entry.arrival_ns, c.t1);
  if (frame.T_world_cam_gt) {
    p.has_ground_truth = true;
    p.T_world_cam_gt = *frame.T_world_cam_gt;
  }
  slam_hist_->add(p.slam_ms);
  slam_cpu_hist_->add(p.slam_cpu_ms);
  pose_hist_->add(p.pose_latency_ms);

  const policies::ProfileMetrics& m = profiles_.profiles[current].metrics;
  const bool profile_has_cost = (m.energy_j_per_frame && std::isfinite(*m.energy_j_per_frame)) ||
                                m.time_per_frame_ms > 0.0;
  p.energy_j = profile_has_cost
                   ? policies::frame_energy_j(options_.energy_model, m.energy_j_per_frame,
                                              m.time_per_frame_ms)
                   : p.slam_ms * 1e-3 * options_.energy_model.processing_power_w;
  mailbox_.add_energy(p.energy_j, frame.t_s);
}

void SlamStage::process_one(const SlamEntry& entry) {
  if (!prepare_pipeline(entry)) return;
  const Frame& frame = pool_[entry.slot];
  const std::uint32_t current = current_profile_.load();
  Call c = watched_process(entry, frame);
  sink_.counters().processed.fetch_add(1);
  frames_per_profile_[current] += 1;

  Notice n;
  n.kind = Notice::Kind::kPose;
  FramePose& p = n.pose;
  account(entry, frame, c, current, p);
  const slam::TrackResult& result = c.result;
  if (c.error.empty() && !c.stalled && !result.T_world_cam.matrix().allFinite()) {
    // A NaN pose would poison the trajectory, the motion model and the restart pose: a fault.
    c.error = "Pipeline::process returned a pose that is not finite (NaN or inf); result discarded";
  }
  if (!c.error.empty() || c.stalled) {
    p.status = PoseStatus::kFailed;
    p.T_world_cam = last_good_pose_;
    if (c.error.empty()) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "Pipeline::process stalled: took %.3f s (watchdog timeout %.3g s); result "
                    "discarded",
                    p.slam_ms * 1e-3, options_.slam_watchdog_timeout_s);
      c.error = buf;
    }
    p.wall_ns = wall_ns();
    sink_.post_notice(std::move(n));
    mailbox_.post_report({{kNotComputed, kNotComputed, true}, frame.t_s, last_good_pose_, false});
    fault(c.error, entry);
    return;
  }
  p.status = to_pose_status(result.status);
  p.T_world_cam = result.T_world_cam;
  p.inlier_fraction = result.quality.inlier_fraction;
  p.residual_m = result.quality.residual_m;
  mailbox_.post_report({{result.quality.inlier_fraction, result.quality.residual_m,
                         p.status == PoseStatus::kLost},
                        frame.t_s, result.T_world_cam, p.status != PoseStatus::kLost});
  if (p.status == PoseStatus::kLost) {
    sink_.counters().tracking_lost.fetch_add(1);
  } else {
    last_good_pose_ = result.T_world_cam;
  }
  report_tracking_change(p);
  p.wall_ns = wall_ns();
  sink_.post_notice(std::move(n));
}

// tracking_lost / tracking_recovered: one event per change, not per lost frame (events are rare).
void SlamStage::report_tracking_change(const FramePose& p) {
  const bool lost = p.status == PoseStatus::kLost;
  if (lost) ++frames_lost_in_a_row_;
  if (lost == tracking_lost_) return;
  tracking_lost_ = lost;
  AdaptationEvent e;
  e.kind = lost ? EventKind::kTrackingLost : EventKind::kTrackingRecovered;
  e.t_s = p.t_s;
  e.frame_index = p.index;
  e.from_profile = p.profile.str();
  char buf[160];
  if (lost) {
    std::snprintf(buf, sizeof buf, "tracking lost at frame %" PRId64 " (inlier fraction %.3g, residual %.3g m)",
                  p.index, p.inlier_fraction, p.residual_m);
  } else {
    std::snprintf(buf, sizeof buf, "tracking recovered at frame %" PRId64 " after %" PRIu64 " lost frames",
                  p.index, frames_lost_in_a_row_);
    frames_lost_in_a_row_ = 0;
  }
  e.reason = buf;
  sink_.post_event(std::move(e));
}

void SlamStage::watchdog_loop() {
  const auto timeout_ns = static_cast<std::int64_t>(options_.slam_watchdog_timeout_s * 1e9);
  const auto period = std::chrono::nanoseconds(
      std::clamp<std::int64_t>(timeout_ns / 4, 1'000'000, 50'000'000));
  std::unique_lock lock(watchdog_mutex_);
  while (!watchdog_stop_) {
    watchdog_cv_.wait_for(lock, period);
    if (watchdog_stop_) break;
    if (busy_call_ == 0 || stalled_call_ == busy_call_) continue;
    const std::int64_t running = steady_ns() - busy_since_ns_;
    if (running <= timeout_ns) continue;
    stalled_call_ = busy_call_;
    const std::int64_t index = busy_index_;
    lock.unlock();
    mailbox_.set_stalled(true);
    AdaptationEvent e;
    e.kind = EventKind::kSlamFault;
    e.frame_index = index;
    e.from_profile = profiles_.names[current_profile_.load()];
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "Pipeline::process on frame %" PRId64
                  " still running after %.3g s (watchdog timeout); frames are gated meanwhile",
                  index, static_cast<double>(running) * 1e-9);
    e.reason = buf;
    sink_.post_event(std::move(e));
    lock.lock();
  }
}

void SlamStage::export_map(const std::string& ply_path) const {
  if (slam_thread_.joinable()) {
    throw std::logic_error("export_map: the SLAM thread still runs (call it after stop())");
  }
  pipeline_->export_map(ply_path);
}

}  // namespace slamadapt::runtime::detail
