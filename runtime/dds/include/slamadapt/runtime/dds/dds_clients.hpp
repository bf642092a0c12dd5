// The other side of the DDS bridge: what a ground station, a flight controller or a test uses to
// follow and steer a runtime over DDS. DdsMonitor subscribes to state / events / decisions with
// the same QoS the bridge publishes them with; DdsCommander sends commands; DdsBatteryPublisher
// publishes battery samples in the ROS 2 or PX4 layout.
//
// None of them owns a thread: DdsMonitor::poll dispatches on the caller's thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <memory>
#include <string>

#include "slamadapt/runtime/dds/dds.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/core/events.hpp"

namespace slamadapt::runtime {

struct DdsMonitorOptions {
  DdsOptions dds;
  bool state = true;
  bool events = true;
  bool decisions = false;
  /// Depth in the events reader's QoS (the reader itself keeps all samples until poll() takes
  /// them, so a burst is never overwritten; a late joiner gets what the bridge kept, i.e.
  /// DdsBridgeOptions::events_depth).
  int events_depth = 100;
};

/// What a monitor's readers see of the writers.
struct DdsReaderStatus {
  std::uint32_t matched = 0;
  std::uint32_t matched_total = 0;
  std::uint32_t incompatible_qos = 0;
};

class DdsMonitor {
 public:
  using StateHandler = std::function<void(const RuntimeState&)>;
  /// AdaptationEvent::sequence is the DDS sample number (AdaptationEvent_.sequence_number).
  using EventHandler = std::function<void(const AdaptationEvent&)>;
  using DecisionHandler = std::function<void(const FrameDecision&)>;

  explicit DdsMonitor(DdsMonitorOptions options);
  DdsMonitor(const DdsMonitor&) = delete;
  DdsMonitor& operator=(const DdsMonitor&) = delete;
  ~DdsMonitor();

  void on_state(StateHandler h);
  void on_event(EventHandler h);
  void on_decision(DecisionHandler h);

  /// Waits up to `timeout` for data, then dispatches every sample that has arrived to the
  /// handlers, in arrival order per topic. Returns the number of samples dispatched.
  int poll(std::chrono::milliseconds timeout);

  [[nodiscard]] DdsReaderStatus state_reader_status() const;
  [[nodiscard]] DdsReaderStatus events_reader_status() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Sends commands to a runtime's bridge (rt/<ns>/slamadapt/commands). Answers come as events.
class DdsCommander {
 public:
  explicit DdsCommander(const DdsOptions& options);
  DdsCommander(const DdsCommander&) = delete;
  DdsCommander& operator=(const DdsCommander&) = delete;
  ~DdsCommander();
  /// Sends `command` as is. `kind_override`, when not empty, replaces the kind name on the wire
  /// (to send a kind this program does not know, e.g. to test a bridge's validation).
  void send(const Command& command, const std::string& kind_override = {});
  /// Blocks until a bridge's command reader matched or `timeout` passes.
  [[nodiscard]] bool wait_for_bridge(std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// A battery sample to publish. soc NaN = unknown (published as NaN percentage / -1 remaining).
struct BatterySample {
  double soc = kNotComputed;
  double voltage_v = kNotComputed;
  bool present = true;
  double stamp_s = 0.0;
};

class DdsBatteryPublisher {
 public:
  /// `topic` empty: the default of `layout` (see DdsBridgeOptions::battery_topic).
  DdsBatteryPublisher(const DdsOptions& options, BatteryInput layout, std::string topic = {});
  DdsBatteryPublisher(const DdsBatteryPublisher&) = delete;
  DdsBatteryPublisher& operator=(const DdsBatteryPublisher&) = delete;
  ~DdsBatteryPublisher();
  /// Publishes one sample. `raw_percentage`, when set, is put on the wire as is (for tests of
  /// out-of-range handling); otherwise the layout's convention is applied to `s.soc`.
  void publish(const BatterySample& s, std::optional<float> raw_percentage = std::nullopt);
  [[nodiscard]] bool wait_for_reader(std::chrono::milliseconds timeout) const;
  [[nodiscard]] const std::string& topic() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamadapt::runtime
