// Plugging a DdsBridge into a Runtime — what `slamadapt run --dds` does, in one call:
//
//   auto bridge = std::make_shared<DdsBridge>(bridge_options);   // topics, QoS, security, commands
//   Runtime runtime(..., std::make_unique<DdsBatteryReader>(bridge));  // only for a DDS battery
//   DdsAttachment dds(runtime, bridge);                          // before runtime.start()
//
// DdsAttachment adds an observer that mirrors decisions, poses, events and state on DDS, a command
// inbox fed by the bridge's validated commands (answered through the runtime, so the answers reach
// events.jsonl too), and a watcher thread that reports DDS readers coming and going as dds_peers
// events; it joins the watcher when destroyed (declare it after the Runtime). The observer runs on
// the runtime's notifier thread (never the frame path); the inbox and the battery reader are
// polled by the gate thread between frames and never block or allocate.
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/core/runtime.hpp"

namespace slamadapt::runtime {

class DdsObserver final : public RuntimeObserver {
 public:
  explicit DdsObserver(std::shared_ptr<DdsBridge> bridge) : bridge_(std::move(bridge)) {}
  void on_decision(const FrameDecision& d) override { bridge_->post_decision(d); }
  void on_pose(const FramePose& p) override { bridge_->post_pose(p); }
  void on_event(const AdaptationEvent& e) override { bridge_->post_event(e); }
  void on_state(const RuntimeState& s) override { bridge_->post_state(s); }

 private:
  std::shared_ptr<DdsBridge> bridge_;
};

class DdsCommandInbox final : public CommandInbox {
 public:
  /// Routes the bridge's answers through the runtime (see DdsBridge::route_answers_to_runtime).
  explicit DdsCommandInbox(std::shared_ptr<DdsBridge> bridge) : bridge_(std::move(bridge)) {
    bridge_->route_answers_to_runtime();
  }
  [[nodiscard]] bool pop(Command& out) override { return bridge_->pop_command(out); }
  [[nodiscard]] bool pop_answer(AdaptationEvent& out) override { return bridge_->pop_answer(out); }

 private:
  std::shared_ptr<DdsBridge> bridge_;
};

/// The latest valid battery sample from DDS; falls back (kFallbackStateOfCharge) while none has
/// arrived, while the state of charge is unknown, or when the last sample is older than `stale_s`
/// of wall time.
class DdsBatteryReader final : public BatteryReader {
 public:
  explicit DdsBatteryReader(std::shared_ptr<DdsBridge> bridge, double stale_s = 10.0)
      : bridge_(std::move(bridge)), stale_s_(stale_s) {}

  [[nodiscard]] BatteryReading read(double /*t_s*/) override {
    const auto r = bridge_->latest_battery();
    if (!r) return {kFallbackStateOfCharge, BatteryStatus::kFallback, "no DDS battery sample yet"};
    if (!r->known()) {
      return {kFallbackStateOfCharge, BatteryStatus::kFallback, "DDS battery: state of charge unknown"};
    }
    const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    if (double(now_ns - r->received_wall_ns) * 1e-9 > stale_s_) {
      return {kFallbackStateOfCharge, BatteryStatus::kFallback, "DDS battery sample is stale"};
    }
    return {r->soc, BatteryStatus::kOk, ""};
  }
  [[nodiscard]] std::string describe() const override {
    return "dds:" + bridge_->options().battery_topic_name();
  }
  [[nodiscard]] std::string last_error() const override {
    return bridge_->stats().last_battery_problem;
  }

 private:
  std::shared_ptr<DdsBridge> bridge_;
  double stale_s_;
};

/// The bridge attached to a runtime for the attachment's lifetime (see the top of this file).
class DdsAttachment {
 public:
  /// Before runtime.start(). The bridge's profile names should be the runtime's.
  DdsAttachment(Runtime& runtime, std::shared_ptr<DdsBridge> bridge);
  /// Joins the peers watcher (stop()).
  ~DdsAttachment();
  DdsAttachment(const DdsAttachment&) = delete;
  DdsAttachment& operator=(const DdsAttachment&) = delete;
  /// Ends the peers watcher; idempotent. The observer and inbox stay with the runtime.
  void stop();
  [[nodiscard]] const std::shared_ptr<DdsBridge>& bridge() const { return bridge_; }

 private:
  void watch_peers(Runtime& runtime);

  std::shared_ptr<DdsBridge> bridge_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread watcher_;
};

}  // namespace slamadapt::runtime
