// DdsMonitor, DdsCommander, DdsBatteryPublisher (see dds_clients.hpp).
#include "slamadapt/runtime/dds/dds_clients.hpp"

#include <limits>
#include <thread>
#include <vector>

#include "dds_core.hpp"
#include "dds_mapping.hpp"

namespace slamadapt::runtime {

using namespace dds_detail;

namespace {

bool wait_matched(dds_entity_t endpoint, bool is_writer, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const MatchStatus m = is_writer ? writer_match_status(endpoint) : reader_match_status(endpoint);
    if (m.current_count > 0) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

DdsReaderStatus to_reader_status(dds_entity_t reader) {
  if (reader <= 0) return {};
  const MatchStatus m = reader_match_status(reader);
  return {m.current_count, m.total_count, m.incompatible_qos_count};
}

}  // namespace

// ---------------------------------------------------------------------------------------------

class DdsMonitor::Impl {
 public:
  explicit Impl(DdsMonitorOptions options) : options_(std::move(options)), participant_(options_.dds) {
    waitset_ = make_entity(dds_create_waitset(participant_.get()), "dds_create_waitset");
    const DdsOptions& o = options_.dds;
    if (options_.state) {
      Qos q;
      set_state_qos(q);
      open(state_, &slamadapt_msgs_msg_dds__State__desc, o.topic(dds_topics::kState), q, 1);
    }
    if (options_.events) {
      // Keep-all on the reader: a burst larger than any depth must not overwrite samples this
      // reader has not taken yet (reliable + keep-all makes the writer wait instead).
      Qos q;
      set_events_qos(q, options_.events_depth);
      q.keep_all();
      open(events_, &slamadapt_msgs_msg_dds__AdaptationEvent__desc, o.topic(dds_topics::kEvents), q, 2);
    }
    if (options_.decisions) {
      Qos q;
      set_decisions_qos(q, 16);
      open(decisions_, &slamadapt_msgs_msg_dds__FrameDecision__desc,
           o.topic(dds_topics::kDecisions), q, 3);
    }
  }

  struct Endpoint {
    Entity topic, reader, condition;
  };

  void open(Endpoint& e, const dds_topic_descriptor_t* desc, const std::string& name, const Qos& q,
            dds_attach_t tag) {
    e.topic = create_topic(participant_, desc, name);
    e.reader = make_entity(dds_create_reader(participant_.get(), e.topic.get(), q.get(), nullptr),
                           "dds_create_reader(" + name + ")");
    e.condition = make_entity(dds_create_readcondition(e.reader.get(), DDS_ANY_STATE),
                              "dds_create_readcondition(" + name + ")");
    check(dds_waitset_attach(waitset_.get(), e.condition.get(), tag), "dds_waitset_attach(" + name + ")");
  }

  template <typename Sample, typename Value, typename Handler>
  int drain(const Endpoint& e, const Handler& handler) {
    if (!e.reader) return 0;
    constexpr int kBatch = 32;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    int count = 0;
    while (true) {
      const dds_return_t n = dds_take(e.reader.get(), samples, infos, kBatch, kBatch);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        Value v;
        from_sample(*static_cast<const Sample*>(samples[i]), v);
        ++count;
        if (handler) handler(v);
      }
      dds_return_loan(e.reader.get(), samples, n);
    }
    return count;
  }

  int poll(std::chrono::milliseconds timeout) {
    dds_attach_t triggered[4];
    dds_waitset_wait(waitset_.get(), triggered, 4, DDS_MSECS(timeout.count()));
    return drain<StateSample, RuntimeState>(state_, on_state_) +
           drain<EventSample, AdaptationEvent>(events_, on_event_) +
           drain<DecisionSample, FrameDecision>(decisions_, on_decision_);
  }

  DdsMonitorOptions options_;
  Participant participant_;
  Entity waitset_;
  Endpoint state_, events_, decisions_;
  StateHandler on_state_;
  EventHandler on_event_;
  DecisionHandler on_decision_;
};

DdsMonitor::DdsMonitor(DdsMonitorOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
DdsMonitor::~DdsMonitor() = default;
void DdsMonitor::on_state(StateHandler h) { impl_->on_state_ = std::move(h); }
void DdsMonitor::on_event(EventHandler h) { impl_->on_event_ = std::move(h); }
void DdsMonitor::on_decision(DecisionHandler h) { impl_->on_decision_ = std::move(h); }
int DdsMonitor::poll(std::chrono::milliseconds timeout) { return impl_->poll(timeout); }
DdsReaderStatus DdsMonitor::state_reader_status() const {
  return to_reader_status(impl_->state_.reader.get());
}
DdsReaderStatus DdsMonitor::events_reader_status() const {
  return to_reader_status(impl_->events_.reader.get());
}

// ---------------------------------------------------------------------------------------------

class DdsCommander::Impl {
 public:
  explicit Impl(const DdsOptions& options) : participant_(options) {
    Qos q;
    set_commands_qos(q);
    topic_ = create_topic(participant_, &slamadapt_msgs_msg_dds__Command__desc,
                          options.topic(dds_topics::kCommands));
    writer_ = make_entity(dds_create_writer(participant_.get(), topic_.get(), q.get(), nullptr),
                          "dds_create_writer(commands)");
  }
  Participant participant_;
  Entity topic_, writer_;
};

DdsCommander::DdsCommander(const DdsOptions& options) : impl_(std::make_unique<Impl>(options)) {}
DdsCommander::~DdsCommander() = default;
void DdsCommander::send(const Command& command, const std::string& kind_override) {
  CommandSample sample{};
  to_sample(command, sample);
  if (!kind_override.empty()) sample.kind = dds_str(kind_override);
  check(dds_write(impl_->writer_.get(), &sample), "dds_write(commands)");
}
bool DdsCommander::wait_for_bridge(std::chrono::milliseconds timeout) const {
  return wait_matched(impl_->writer_.get(), true, timeout);
}

// ---------------------------------------------------------------------------------------------

class DdsBatteryPublisher::Impl {
 public:
  Impl(const DdsOptions& options, BatteryInput layout, std::string topic)
      : participant_(options), layout_(layout) {
    if (layout == BatteryInput::kNone) {
      throw std::invalid_argument("DdsBatteryPublisher: layout must be ROS 2 or PX4, not none");
    }
    DdsBridgeOptions defaults;
    defaults.dds = options;
    defaults.battery = layout;
    defaults.battery_topic = std::move(topic);
    defaults.validate();
    topic_name_ = defaults.battery_topic_name();
    Qos q;
    q.reliable().volatile_durability().keep_last(10);  // ROS 2's default publisher QoS
    topic_ = create_topic(participant_,
                          layout == BatteryInput::kPx4BatteryStatus
                              ? &px4_msgs_msg_dds__BatteryStatus__desc
                              : &sensor_msgs_msg_dds__BatteryState__desc,
                          topic_name_);
    writer_ = make_entity(dds_create_writer(participant_.get(), topic_.get(), q.get(), nullptr),
                          "dds_create_writer(" + topic_name_ + ")");
  }
  Participant participant_;
  BatteryInput layout_;
  std::string topic_name_;
  Entity topic_, writer_;
};

DdsBatteryPublisher::DdsBatteryPublisher(const DdsOptions& options, BatteryInput layout,
                                         std::string topic)
    : impl_(std::make_unique<Impl>(options, layout, std::move(topic))) {}
DdsBatteryPublisher::~DdsBatteryPublisher() = default;

void DdsBatteryPublisher::publish(const BatterySample& s, std::optional<float> raw_percentage) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  if (impl_->layout_ == BatteryInput::kPx4BatteryStatus) {
    Px4BatterySample m{};
    m.timestamp = s.stamp_s > 0.0 ? static_cast<std::uint64_t>(s.stamp_s * 1e6) : 0;
    m.connected = s.present;
    m.voltage_v = s.voltage_v == s.voltage_v ? float(s.voltage_v) : 0.0f;
    m.voltage_filtered_v = m.voltage_v;
    m.current_a = -1.0f;
    m.current_average_a = -1.0f;
    m.discharged_mah = -1.0f;
    m.remaining = raw_percentage ? *raw_percentage : (s.soc == s.soc ? float(s.soc) : -1.0f);
    m.scale = -1.0f;
    m.time_remaining_s = kNaN;
    m.temperature = kNaN;
    check(dds_write(impl_->writer_.get(), &m), "dds_write(" + impl_->topic_name_ + ")");
    return;
  }
  Ros2BatterySample m{};
  seconds_stamp(s.stamp_s, m.header.stamp.sec, m.header.stamp.nanosec);
  m.header.frame_id = dds_str("");
  m.voltage = s.voltage_v == s.voltage_v ? float(s.voltage_v) : kNaN;
  m.temperature = kNaN;
  m.current = kNaN;
  m.charge = kNaN;
  m.capacity = kNaN;
  m.design_capacity = kNaN;
  m.percentage = raw_percentage ? *raw_percentage : (s.soc == s.soc ? float(s.soc) : kNaN);
  m.present = s.present;
  m.location = dds_str("");
  m.serial_number = dds_str("");
  check(dds_write(impl_->writer_.get(), &m), "dds_write(" + impl_->topic_name_ + ")");
}

bool DdsBatteryPublisher::wait_for_reader(std::chrono::milliseconds timeout) const {
  return wait_matched(impl_->writer_.get(), true, timeout);
}
const std::string& DdsBatteryPublisher::topic() const { return impl_->topic_name_; }

}  // namespace slamadapt::runtime
