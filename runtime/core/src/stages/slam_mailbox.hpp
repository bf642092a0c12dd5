// Internal: everything the SLAM stage tells the gate stage, in one place. The SLAM thread (and its
// watchdog) fill it; the gate thread takes from it between frames, never blocking: a tracking
// report per processed frame (the gate's closed loop and its motion model), the energy charged
// for processed frames, a reset request after a pipeline restart, the stall and stop flags.
#pragma once

#include <atomic>
#include <mutex>

#include <Eigen/Geometry>

#include "slamadapt/policies/tracking_guard.hpp"
#include "slamadapt/runtime/core/queue.hpp"

namespace slamadapt::runtime::detail {

class SlamMailbox {
 public:
  /// After each processed frame: its tracking quality and, when tracked, its pose.
  struct TrackingReport {
    policies::TrackingQuality quality;
    double t_s = 0.0;
    Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
    bool good = false;  ///< the pose is a tracked one (not lost, not failed)
  };

  explicit SlamMailbox(std::size_t report_capacity = 16) : reports_(report_capacity) {}

  // SLAM side.
  /// A full mailbox drops its oldest report.
  void post_report(TrackingReport&& r) {
    TrackingReport dropped;
    (void)reports_.push_drop_oldest(std::move(r), dropped);
  }
  void add_energy(double energy_j, double t_s) {
    std::lock_guard lock(energy_mutex_);
    energy_pending_j_ += energy_j;
    energy_pending_t_s_ = t_s;
    ++energy_pending_frames_;
  }
  void request_reset() { reset_requested_ = true; }
  void set_stalled(bool stalled) { stalled_ = stalled; }
  void set_run_stopped() { run_stopped_ = true; }

  // Gate side.
  /// The oldest report not taken yet; false when none.
  bool take_report(TrackingReport& out) { return reports_.try_pop(out) == PopStatus::kValue; }
  /// Energy charged since the last call (joules, and the last frame's stamp); false when none.
  bool take_energy(double& energy_j, double& t_s) {
    std::lock_guard lock(energy_mutex_);
    if (energy_pending_frames_ == 0) return false;
    energy_j = energy_pending_j_;
    t_s = energy_pending_t_s_;
    energy_pending_j_ = 0.0;
    energy_pending_frames_ = 0;
    return true;
  }
  /// True once after each pipeline restart: the gate must forget its reference.
  bool take_reset_request() { return reset_requested_.exchange(false); }

  // Any thread.
  [[nodiscard]] bool stalled() const { return stalled_.load(); }
  /// The SLAM stage asked the runtime to stop (a fault it cannot recover from).
  [[nodiscard]] bool run_stopped() const { return run_stopped_.load(); }

 private:
  BoundedQueue<TrackingReport> reports_;
  std::mutex energy_mutex_;
  double energy_pending_j_ = 0.0;
  double energy_pending_t_s_ = 0.0;
  int energy_pending_frames_ = 0;
  std::atomic<bool> reset_requested_{false};
  std::atomic<bool> stalled_{false};
  std::atomic<bool> run_stopped_{false};
};

}  // namespace slamadapt::runtime::detail
