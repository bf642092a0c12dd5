// The DDS bridge: mirrors the runtime's state, adaptation events and per-frame decisions on DDS,
// and brings battery readings and commands in. It never touches the frame path beyond a copy:
//
//   runtime threads ──post_state/post_event/post_decision──▶ bounded buffers ──▶ DDS thread ─▶ DDS
//   runtime (frame boundary) ◀──latest_battery / pop_command── inboxes ◀── DDS thread ◀── DDS
//
// The bridge owns one thread (joined by the destructor, after it publishes what is still queued).
// post_state and post_decision are non-blocking and allocation-free (RuntimeState and
// FrameDecision hold no heap memory); post_event copies strings (events are rare). Full policies:
// state is a latest-value slot; decisions and events are bounded rings that drop the oldest and
// count it (DdsBridgeStats), so a slow DDS side can never stall a frame. Event sample numbers on
// DDS (AdaptationEvent_.sequence_number) count the topic's samples from 0, so a gap means a drop.
//
// Commands arrive on rt/<ns>/slamadapt/commands. They are opt-in: with `accept_commands = false`
// (the default) every command is rejected ("commands are disabled by configuration"). Otherwise the
// bridge rate-limits them (a token bucket: `command_burst` at once, `command_rate_hz` sustained),
// validates each (a known kind, the fields that kind needs, the profile names it was given), and
// queues the valid ones in a bounded inbox until the runtime pops them at a frame boundary. Every
// command is answered with an event command_accepted or command_rejected carrying the command id
// and the reason ("rate limited: ...", "dropped: queue full ...", the broken rule). The origin of a
// command is the DDS publication it came from ("dds:<participant GUID>"), never what the sample
// claims (the claim is kept beside it: "dds:<guid> (claims 'groundstation-1')").
//
// Where answers go: a bridge on its own writes them on the events topic itself. Once a
// DdsCommandInbox plugs it into a Runtime (route_answers_to_runtime), the runtime answers accepted
// commands when it applies them, and the bridge's own rejections go to the runtime too
// (pop_answer), so every answer is one event of the run: in events.jsonl and on DDS alike.
//
// Topics, QoS and the message layouts are in docs/dds.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "slamadapt/runtime/dds/dds.hpp"
#include "slamadapt/runtime/core/events.hpp"

namespace slamadapt::runtime {

/// Which battery topic layout the bridge reads.
enum class BatteryInput {
  kNone,               ///< no battery topic
  kRos2BatteryState,   ///< sensor_msgs/msg/BatteryState (default topic rt/<ns>/battery_state)
  kPx4BatteryStatus,   ///< px4_msgs/msg/BatteryStatus, PX4 v1.14 (rt/fmu/out/battery_status)
};

/// A battery sample converted to what the gate uses. The conventions of both layouts are mapped
/// here: ROS 2 percentage is 0..1 with NaN = unknown (when it is NaN but charge and capacity are
/// known and positive, soc = charge / capacity); `present == false` means unknown. PX4 `remaining`
/// is 0..1 with -1 = unknown; `connected == false` means unknown. Values outside [0, 1] (e.g. a
/// driver publishing 0..100) are rejected, not guessed at: the sample counts as invalid.
struct DdsBatteryReading {
  double soc = kNotComputed;        ///< state of charge in [0, 1]; NaN when unknown
  double voltage_v = kNotComputed;  ///< NaN when unknown
  double stamp_s = kNotComputed;    ///< the sample's own time stamp, seconds (its clock)
  std::int64_t received_wall_ns = 0;
  BatteryInput layout = BatteryInput::kRos2BatteryState;
  [[nodiscard]] bool known() const { return soc == soc; }
};

struct DdsBridgeOptions {
  DdsOptions dds;
  /// Events: keep-last depth on the writer (and its durability service): a late joiner gets the
  /// last `events_depth` events.
  int events_depth = 100;
  /// Decisions: keep-last depth (ROS 2 sensor-data QoS uses 5).
  int decisions_depth = 5;
  bool publish_decisions = true;
  /// Poses: for every processed frame that tracked (PoseStatus kOk or kDegraded),
  /// geometry_msgs/PoseStamped on rt/<ns>/slamadapt/pose and nav_msgs/Odometry on
  /// rt/<ns>/slamadapt/odom (sensor-data QoS), and the transform map_frame -> camera_frame on rt/tf
  /// (tf2's QoS). Lost and failed frames publish nothing (counted in DdsBridgeStats).
  bool publish_pose = true;
  std::string map_frame = "map";        ///< header.frame_id of pose, odom and tf
  std::string camera_frame = "camera";  ///< child_frame_id of odom and tf
  std::size_t pose_queue_capacity = 64;  ///< runtime -> DDS thread (full: drop oldest, counted)
  /// Bounded buffers between the runtime and the DDS thread (full: drop oldest, counted).
  std::size_t event_queue_capacity = 4096;
  std::size_t decision_queue_capacity = 64;
  BatteryInput battery = BatteryInput::kRos2BatteryState;
  /// Empty: rt/<ns>/battery_state (ROS 2 layout; "rt/battery_state" without namespace) or
  /// rt/fmu/out/battery_status (PX4 layout).
  std::string battery_topic;
  /// Commands are opt-in. false: every command is answered "rejected: commands are disabled by
  /// configuration".
  bool accept_commands = false;
  std::size_t command_queue_capacity = 32;
  /// Rate limit (token bucket): up to `command_burst` commands at once, refilled at
  /// `command_rate_hz`; a command beyond it is rejected "rate limited".
  double command_rate_hz = 10.0;
  int command_burst = 20;
  /// Rejections waiting for the runtime (route_answers_to_runtime); when full, the bridge writes
  /// the answer on DDS itself (it then misses events.jsonl; counted in answers_not_routed).
  std::size_t answer_queue_capacity = 4096;
  /// Profiles a force_profile command may name (the loaded profile file's names).
  std::vector<std::string> profile_names;

  /// Throws std::invalid_argument naming the field and the rule.
  void validate() const;
  /// The battery topic in effect.
  [[nodiscard]] std::string battery_topic_name() const;
};

/// Counters since construction (all monotonic).
struct DdsBridgeStats {
  std::uint64_t states_published = 0;
  std::uint64_t events_published = 0;
  std::uint64_t decisions_published = 0;
  std::uint64_t poses_published = 0;    ///< frames published as pose + odom + tf
  std::uint64_t poses_untracked = 0;    ///< lost or failed frames: nothing published
  std::uint64_t poses_dropped = 0;      ///< pose ring full: oldest dropped
  std::uint64_t events_dropped = 0;     ///< event ring full: oldest dropped
  std::uint64_t decisions_dropped = 0;  ///< decision ring full: oldest dropped
  std::uint64_t write_failures = 0;     ///< dds_write returned an error (e.g. timeout)
  std::uint64_t commands_received = 0;
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t commands_rate_limited = 0;  ///< of commands_rejected: over the rate limit
  std::uint64_t answers_not_routed = 0;     ///< answer queue full: written on DDS only
  std::uint64_t battery_samples = 0;    ///< samples taken, valid or not
  std::uint64_t battery_invalid = 0;    ///< samples with an out-of-range value (ignored)
  std::string last_battery_problem;     ///< why the last invalid sample was rejected
};

/// What the writers see of their readers (from the matched / incompatible-QoS statuses).
struct DdsWriterStatus {
  std::uint32_t matched = 0;           ///< readers matched now
  std::uint32_t matched_total = 0;     ///< readers ever matched
  std::uint32_t incompatible_qos = 0;  ///< readers refused for incompatible QoS
};

class DdsBridge {
 public:
  /// Creates the participant, topics, writers and readers, and starts the DDS thread. Throws
  /// std::invalid_argument for bad options and DdsError when Cyclone refuses.
  explicit DdsBridge(DdsBridgeOptions options);
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;
  /// Publishes what is still queued, stops and joins the DDS thread.
  ~DdsBridge();

  /// Any thread; non-blocking; no allocation. The latest state wins.
  void post_state(const RuntimeState& state) noexcept;
  /// Any thread; non-blocking; copies the strings.
  void post_event(const AdaptationEvent& event);
  /// Any thread; non-blocking; no allocation.
  void post_decision(const FrameDecision& decision) noexcept;
  /// Any thread; non-blocking; no allocation. Poses must come in frame order (the twist is taken
  /// from consecutive tracked poses).
  void post_pose(const FramePose& pose) noexcept;

  /// The latest valid battery reading, if any arrived. Non-blocking.
  [[nodiscard]] std::optional<DdsBatteryReading> latest_battery() const;
  /// Takes the oldest accepted command; false when there is none. Non-blocking.
  [[nodiscard]] bool pop_command(Command& out);
  /// From now on the runtime answers: accepted commands when it applies them, the bridge's
  /// rejections through pop_answer (DdsCommandInbox calls this). Any thread.
  void route_answers_to_runtime();
  /// Takes the oldest rejection waiting for the runtime; false when there is none. Non-blocking.
  [[nodiscard]] bool pop_answer(AdaptationEvent& out);
  /// Replaces the profile names force_profile is checked against (e.g. after a profile reload).
  void set_profile_names(std::vector<std::string> names);

  [[nodiscard]] DdsBridgeStats stats() const;
  [[nodiscard]] DdsWriterStatus state_writer_status() const;
  [[nodiscard]] DdsWriterStatus events_writer_status() const;
  /// Blocks until the state writer has at least `n` matched readers or `timeout` passes.
  [[nodiscard]] bool wait_for_state_readers(std::uint32_t n, std::chrono::milliseconds timeout) const;
  [[nodiscard]] const DdsBridgeOptions& options() const;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Checks a command as the bridge does before queueing it (exposed for tests and fuzzing).
[[nodiscard]] CommandResult validate_dds_command(const Command& command,
                                                 const std::vector<std::string>& profile_names);

}  // namespace slamadapt::runtime
