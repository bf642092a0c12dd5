// Internal: DdsBridge::Impl, shared by dds_bridge.cpp (options, writers, the DDS thread's loop and
// publishing) and dds_bridge_inputs.cpp (the commands and battery readers).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dds_core.hpp"
#include "dds_mapping.hpp"
#include "slamadapt/runtime/core/queue.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"

namespace slamadapt::runtime {

class DdsBridge::Impl {
 public:
  explicit Impl(DdsBridgeOptions options);
  ~Impl();

  void post_state(const RuntimeState& s) noexcept;
  void post_event(const AdaptationEvent& e);
  void post_decision(const FrameDecision& d) noexcept;
  void post_pose(const FramePose& p) noexcept;

  std::optional<DdsBatteryReading> latest_battery() const {
    const std::lock_guard lock(in_mutex_);
    return battery_;
  }

  bool pop_command(Command& out) {
    return commands_.try_pop(out) == PopStatus::kValue;
  }

  void route_answers_to_runtime() { route_answers_.store(true); }

  bool pop_answer(AdaptationEvent& out) { return answers_.try_pop(out) == PopStatus::kValue; }

  void set_profile_names(std::vector<std::string> names) {
    const std::lock_guard lock(in_mutex_);
    options_.profile_names = std::move(names);
  }

  DdsBridgeStats stats() const;
  static DdsWriterStatus status_of(dds_entity_t writer);
  DdsWriterStatus state_status() const { return status_of(state_writer_.get()); }
  DdsWriterStatus events_status() const { return status_of(events_writer_.get()); }

  const DdsBridgeOptions& options() const { return options_; }

 private:
  // Construction (dds_bridge.cpp), in this order: writers, then the waitset and the readers.
  void create_writers();
  void create_pose_writers();
  void create_waitset_and_readers();

  // The DDS thread (dds_bridge.cpp).
  void run();
  void publish_pending();
  void publish_poses();
  void write_event(const AdaptationEvent& e);
  void count_write(dds_return_t rc, std::uint64_t& counter);

  // Commands and battery, on the DDS thread (dds_bridge_inputs.cpp).
  void answer(const Command& c, const std::string& kind_name, const CommandResult& r);
  std::string origin_of(dds_instance_handle_t publication);
  bool take_command_token();
  void take_commands();
  void handle_command(dds_detail::ParsedCommand& parsed);
  template <typename Sample>
  void take_battery_as();
  void take_battery();

  DdsBridgeOptions options_;
  dds_detail::Participant participant_;
  dds_detail::Entity state_topic_, state_writer_, events_topic_, events_writer_, decisions_topic_,
      decisions_writer_;
  dds_detail::Entity pose_topic_, pose_writer_, odom_topic_, odom_writer_, tf_topic_, tf_writer_;
  dds_detail::Entity waitset_, wake_;
  dds_detail::Entity commands_topic_, commands_reader_, commands_cond_;
  dds_detail::Entity battery_topic_, battery_reader_, battery_cond_;

  // Runtime -> DDS (guarded by out_mutex_).
  mutable std::mutex out_mutex_;
  RuntimeState state_;
  bool state_dirty_ = false;
  BoundedQueue<AdaptationEvent> events_;
  BoundedQueue<FrameDecision> decisions_;
  BoundedQueue<FramePose> poses_;
  DdsBridgeStats stats_;
  // DDS thread only.
  RuntimeState state_out_;
  FramePose previous_pose_;  ///< the last tracked pose published (for the odometry twist)
  bool have_previous_pose_ = false;
  std::uint64_t next_event_number_ = 0;
  int events_since_ack_wait_ = 0;  ///< events written in the current ack window
  std::chrono::steady_clock::time_point ack_window_start_{};

  // DDS -> runtime (guarded by in_mutex_).
  mutable std::mutex in_mutex_;
  std::optional<DdsBatteryReading> battery_;
  BoundedQueue<Command> commands_;  ///< its own lock: the runtime's gate thread pops
  BoundedQueue<AdaptationEvent> answers_;  ///< rejections for the runtime; its own lock
  DdsBridgeStats in_stats_;
  std::atomic<bool> route_answers_{false};
  // DDS thread only: the rate limit and the origins of command writers.
  double command_tokens_;
  std::chrono::steady_clock::time_point tokens_refilled_;
  std::map<dds_instance_handle_t, std::string> origins_;

  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace slamadapt::runtime
