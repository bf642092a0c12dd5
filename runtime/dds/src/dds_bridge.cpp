// The DDS bridge (see dds_bridge.hpp): its options, the buffers filled by runtime threads and the
// one DDS thread that publishes them (its commands and battery readers: dds_bridge_inputs.cpp).
#include "slamadapt/runtime/dds/dds_bridge.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "dds_bridge_impl.hpp"
#include "dds_core.hpp"
#include "slamadapt/runtime/core/queue.hpp"
#include "dds_mapping.hpp"
#include "dds_pose.hpp"

namespace slamadapt::runtime {

using namespace dds_detail;

namespace {

/// Queues toward DDS drop their oldest entry when full: the bridge must never hold the runtime up.
/// Returns false when an entry was dropped.
template <typename T>
bool push_drop_oldest(BoundedQueue<T>& queue, const T& value) {
  T dropped;
  return queue.push_drop_oldest(T(value), dropped) != PushStatus::kDroppedOldest;
}

/// tf2 frame ids: not empty, no leading '/' (tf2 refuses those), no white space.
void validate_frame_id(const std::string& id, const char* field) {
  const bool bad_char = std::any_of(id.begin(), id.end(), [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
  });
  if (id.empty() || id.front() == '/' || bad_char) {
    throw std::invalid_argument(std::string("dds_bridge.") + field + ": '" + id +
                                "' must be a tf2 frame id (not empty, no leading '/', no spaces)");
  }
}

}  // namespace

void DdsBridgeOptions::validate() const {
  dds.validate();
  if (events_depth < 1 || events_depth > 100000) {
    throw std::invalid_argument("dds_bridge.events_depth: must be in 1..100000, got " +
                                std::to_string(events_depth));
  }
  if (decisions_depth < 1 || decisions_depth > 1000) {
    throw std::invalid_argument("dds_bridge.decisions_depth: must be in 1..1000, got " +
                                std::to_string(decisions_depth));
  }
  if (event_queue_capacity < 1) throw std::invalid_argument("dds_bridge.event_queue_capacity: must be >= 1");
  if (decision_queue_capacity < 1) {
    throw std::invalid_argument("dds_bridge.decision_queue_capacity: must be >= 1");
  }
  if (publish_pose) {
    validate_frame_id(map_frame, "map_frame");
    validate_frame_id(camera_frame, "camera_frame");
    if (map_frame == camera_frame) {
      throw std::invalid_argument("dds_bridge.camera_frame: must differ from map_frame ('" +
                                  map_frame + "')");
    }
    if (pose_queue_capacity < 1) throw std::invalid_argument("dds_bridge.pose_queue_capacity: must be >= 1");
  }
  if (command_queue_capacity < 1) {
    throw std::invalid_argument("dds_bridge.command_queue_capacity: must be >= 1");
  }
  if (!(command_rate_hz > 0.0) || !std::isfinite(command_rate_hz)) {
    throw std::invalid_argument("dds_bridge.command_rate_hz: must be finite and > 0, got " +
                                std::to_string(command_rate_hz));
  }
  if (command_burst < 1) {
    throw std::invalid_argument("dds_bridge.command_burst: must be >= 1, got " +
                                std::to_string(command_burst));
  }
  if (answer_queue_capacity < 1) {
    throw std::invalid_argument("dds_bridge.answer_queue_capacity: must be >= 1");
  }
  if (!battery_topic.empty() && battery_topic.rfind("rt/", 0) != 0) {
    throw std::invalid_argument("dds_bridge.battery_topic: '" + battery_topic +
                                "' must be a DDS topic name of a ROS 2 topic (start with 'rt/')");
  }
}

std::string DdsBridgeOptions::battery_topic_name() const {
  if (!battery_topic.empty()) return battery_topic;
  if (battery == BatteryInput::kPx4BatteryStatus) return "rt/fmu/out/battery_status";
  return dds.ns.empty() ? std::string("rt/battery_state") : "rt/" + dds.ns + "/battery_state";
}

DdsBridge::Impl::Impl(DdsBridgeOptions options)
    : options_((options.validate(), std::move(options))),
      participant_(options_.dds),
      events_(options_.event_queue_capacity),
      decisions_(options_.decision_queue_capacity),
      poses_(options_.pose_queue_capacity),
      commands_(options_.command_queue_capacity),
      answers_(options_.answer_queue_capacity),
      command_tokens_(options_.command_burst),
      tokens_refilled_(std::chrono::steady_clock::now()) {
  create_writers();
  create_waitset_and_readers();
  thread_ = std::thread([this] { run(); });
}

void DdsBridge::Impl::create_writers() {
  const DdsOptions& o = options_.dds;
  {
    Qos q;
    set_state_qos(q);
    state_topic_ = create_topic(participant_, &slamadapt_msgs_msg_dds__State__desc,
                                o.topic(dds_topics::kState));
    state_writer_ = make_entity(dds_create_writer(participant_.get(), state_topic_.get(),
                                                  q.get(), nullptr),
                                "dds_create_writer(state)");
  }
  {
    Qos q;
    set_events_qos(q, options_.events_depth);
    events_topic_ = create_topic(participant_, &slamadapt_msgs_msg_dds__AdaptationEvent__desc,
                                 o.topic(dds_topics::kEvents));
    events_writer_ = make_entity(dds_create_writer(participant_.get(), events_topic_.get(),
                                                   q.get(), nullptr),
                                 "dds_create_writer(events)");
  }
  if (options_.publish_decisions) {
    Qos q;
    set_decisions_qos(q, options_.decisions_depth);
    decisions_topic_ = create_topic(participant_, &slamadapt_msgs_msg_dds__FrameDecision__desc,
                                    o.topic(dds_topics::kDecisions));
    decisions_writer_ = make_entity(dds_create_writer(participant_.get(),
                                                      decisions_topic_.get(), q.get(), nullptr),
                                    "dds_create_writer(decisions)");
  }
  if (options_.publish_pose) create_pose_writers();
}

void DdsBridge::Impl::create_pose_writers() {
  const DdsOptions& o = options_.dds;
  Qos pose_qos;
  set_pose_qos(pose_qos);
  pose_topic_ = create_topic(participant_, &geometry_msgs_msg_dds__PoseStamped__desc,
                             o.topic(dds_topics::kPose));
  pose_writer_ = make_entity(dds_create_writer(participant_.get(), pose_topic_.get(),
                                               pose_qos.get(), nullptr),
                             "dds_create_writer(pose)");
  odom_topic_ = create_topic(participant_, &nav_msgs_msg_dds__Odometry__desc,
                             o.topic(dds_topics::kOdom));
  odom_writer_ = make_entity(dds_create_writer(participant_.get(), odom_topic_.get(),
                                               pose_qos.get(), nullptr),
                             "dds_create_writer(odom)");
  Qos tf_qos;
  set_tf_qos(tf_qos);
  tf_topic_ = create_topic(participant_, &tf2_msgs_msg_dds__TFMessage__desc,
                           std::string(dds_topics::kTf));
  tf_writer_ = make_entity(dds_create_writer(participant_.get(), tf_topic_.get(),
                                             tf_qos.get(), nullptr),
                           "dds_create_writer(tf)");
}

void DdsBridge::Impl::create_waitset_and_readers() {
  const DdsOptions& o = options_.dds;
  waitset_ = make_entity(dds_create_waitset(participant_.get()), "dds_create_waitset");
  wake_ = make_entity(dds_create_guardcondition(participant_.get()), "dds_create_guardcondition");
  check(dds_waitset_attach(waitset_.get(), wake_.get(), 0), "dds_waitset_attach(wake)");
  {
    Qos q;
    set_commands_qos(q);
    commands_topic_ = create_topic(participant_, &slamadapt_msgs_msg_dds__Command__desc,
                                   o.topic(dds_topics::kCommands));
    commands_reader_ = make_entity(dds_create_reader(participant_.get(), commands_topic_.get(),
                                                     q.get(), nullptr),
                                   "dds_create_reader(commands)");
    commands_cond_ = make_entity(dds_create_readcondition(commands_reader_.get(), DDS_ANY_STATE),
                                 "dds_create_readcondition(commands)");
    check(dds_waitset_attach(waitset_.get(), commands_cond_.get(), 1), "dds_waitset_attach(commands)");
  }
  if (options_.battery != BatteryInput::kNone) {
    Qos q;
    set_sensor_reader_qos(q, 4);
    const dds_topic_descriptor_t* desc = options_.battery == BatteryInput::kPx4BatteryStatus
                                             ? &px4_msgs_msg_dds__BatteryStatus__desc
                                             : &sensor_msgs_msg_dds__BatteryState__desc;
    battery_topic_ = create_topic(participant_, desc, options_.battery_topic_name());
    battery_reader_ = make_entity(dds_create_reader(participant_.get(), battery_topic_.get(),
                                                    q.get(), nullptr),
                                  "dds_create_reader(battery)");
    battery_cond_ = make_entity(dds_create_readcondition(battery_reader_.get(), DDS_ANY_STATE),
                                "dds_create_readcondition(battery)");
    check(dds_waitset_attach(waitset_.get(), battery_cond_.get(), 2), "dds_waitset_attach(battery)");
  }
}

DdsBridge::Impl::~Impl() {
  stop_.store(true);
  dds_set_guardcondition(wake_.get(), true);
  thread_.join();
}

void DdsBridge::Impl::post_state(const RuntimeState& s) noexcept {
  {
    const std::lock_guard lock(out_mutex_);
    state_ = s;
    state_dirty_ = true;
  }
  dds_set_guardcondition(wake_.get(), true);
}

void DdsBridge::Impl::post_event(const AdaptationEvent& e) {
  {
    const std::lock_guard lock(out_mutex_);
    if (!push_drop_oldest(events_, e)) ++stats_.events_dropped;
  }
  dds_set_guardcondition(wake_.get(), true);
}

void DdsBridge::Impl::post_decision(const FrameDecision& d) noexcept {
  if (!options_.publish_decisions) return;
  {
    const std::lock_guard lock(out_mutex_);
    if (!push_drop_oldest(decisions_, d)) ++stats_.decisions_dropped;
  }
  dds_set_guardcondition(wake_.get(), true);
}

void DdsBridge::Impl::post_pose(const FramePose& p) noexcept {
  if (!options_.publish_pose) return;
  {
    const std::lock_guard lock(out_mutex_);
    if (!push_drop_oldest(poses_, p)) ++stats_.poses_dropped;
  }
  dds_set_guardcondition(wake_.get(), true);
}

DdsBridgeStats DdsBridge::Impl::stats() const {
  DdsBridgeStats s;
  {
    const std::lock_guard lock(out_mutex_);
    s = stats_;
  }
  const std::lock_guard lock(in_mutex_);
  s.commands_received = in_stats_.commands_received;
  s.commands_accepted = in_stats_.commands_accepted;
  s.commands_rejected = in_stats_.commands_rejected;
  s.commands_rate_limited = in_stats_.commands_rate_limited;
  s.answers_not_routed = in_stats_.answers_not_routed;
  s.battery_samples = in_stats_.battery_samples;
  s.battery_invalid = in_stats_.battery_invalid;
  s.last_battery_problem = in_stats_.last_battery_problem;
  return s;
}

DdsWriterStatus DdsBridge::Impl::status_of(dds_entity_t writer) {
  const MatchStatus m = writer_match_status(writer);
  return {m.current_count, m.total_count, m.incompatible_qos_count};
}

void DdsBridge::Impl::run() {
  std::vector<dds_attach_t> triggered(4);
  while (true) {
    const dds_return_t n = dds_waitset_wait(waitset_.get(), triggered.data(), triggered.size(),
                                            DDS_MSECS(100));
    if (n > 0) dds_set_guardcondition(wake_.get(), false);
    const bool stopping = stop_.load();
    publish_pending();
    take_commands();
    take_battery();
    if (stopping) {
      publish_pending();  // whatever was posted while we published
      return;
    }
  }
}

void DdsBridge::Impl::publish_pending() {
  bool have_state = false;
  {
    const std::lock_guard lock(out_mutex_);
    if (state_dirty_) {
      state_out_ = state_;
      state_dirty_ = false;
      have_state = true;
    }
  }
  if (have_state) {
    StateSample sample{};
    to_sample(state_out_, sample);
    count_write(dds_write(state_writer_.get(), &sample), stats_.states_published);
  }
  AdaptationEvent e;
  while (true) {
    {
      const std::lock_guard lock(out_mutex_);
      if (events_.try_pop(e) != PopStatus::kValue) break;
    }
    write_event(e);
  }
  if (options_.publish_decisions) {
    FrameDecision d;
    while (true) {
      {
        const std::lock_guard lock(out_mutex_);
        if (decisions_.try_pop(d) != PopStatus::kValue) break;
      }
      DecisionSample sample{};
      to_sample(d, sample);
      count_write(dds_write(decisions_writer_.get(), &sample), stats_.decisions_published);
    }
  }
  if (options_.publish_pose) publish_poses();
}

void DdsBridge::Impl::publish_poses() {
  FramePose p;
  while (true) {
    {
      const std::lock_guard lock(out_mutex_);
      if (poses_.try_pop(p) != PopStatus::kValue) break;
    }
    if (p.status != PoseStatus::kOk && p.status != PoseStatus::kDegraded) {
      const std::lock_guard lock(out_mutex_);
      ++stats_.poses_untracked;
      continue;
    }
    // The twist needs the previous tracked pose; after a loss it restarts from zero.
    const CameraTwist twist = have_previous_pose_
                                  ? twist_between(previous_pose_.T_world_cam, p.T_world_cam,
                                                  p.t_s - previous_pose_.t_s)
                                  : CameraTwist{};
    PoseSamples samples;
    to_samples(p, twist, options_.map_frame, options_.camera_frame, samples);
    const bool ok = dds_write(pose_writer_.get(), &samples.pose) >= 0 &&
                    dds_write(odom_writer_.get(), &samples.odom) >= 0 &&
                    dds_write(tf_writer_.get(), &samples.tf) >= 0;
    count_write(ok ? 0 : DDS_RETCODE_ERROR, stats_.poses_published);
    previous_pose_ = p;
    have_previous_pose_ = true;
  }
}

void DdsBridge::Impl::write_event(const AdaptationEvent& e) {
  // The events writer is reliable and keep-last N, N = events_depth (set_events_qos): a sample
  // not yet acknowledged by a reliable reader when N newer ones follow is dropped from its
  // history, i.e. lost for that reader. So when N/2 events were written within a second, the
  // bridge thread waits (at most 200 ms, so a stuck reader cannot stall it) for the readers to
  // acknowledge; the rest of a burst waits in the bridge's queue meanwhile. At ordinary event
  // rates it never waits.
  const auto now = std::chrono::steady_clock::now();
  if (now - ack_window_start_ > std::chrono::seconds(1)) {
    ack_window_start_ = now;
    events_since_ack_wait_ = 0;
  }
  if (events_since_ack_wait_ >= std::max(1, options_.events_depth / 2)) {
    dds_wait_for_acks(events_writer_.get(), DDS_MSECS(200));
    ack_window_start_ = std::chrono::steady_clock::now();
    events_since_ack_wait_ = 0;
  }
  EventSample sample{};
  to_sample(e, next_event_number_, sample);
  if (dds_write(events_writer_.get(), &sample) >= 0) {
    ++events_since_ack_wait_;
    ++next_event_number_;
    const std::lock_guard lock(out_mutex_);
    ++stats_.events_published;
  } else {
    const std::lock_guard lock(out_mutex_);
    ++stats_.write_failures;
  }
}

void DdsBridge::Impl::count_write(dds_return_t rc, std::uint64_t& counter) {
  const std::lock_guard lock(out_mutex_);
  if (rc >= 0) {
    ++counter;
  } else {
    ++stats_.write_failures;
  }
}

DdsBridge::DdsBridge(DdsBridgeOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
DdsBridge::~DdsBridge() = default;
void DdsBridge::post_state(const RuntimeState& state) noexcept { impl_->post_state(state); }
void DdsBridge::post_event(const AdaptationEvent& event) { impl_->post_event(event); }
void DdsBridge::post_decision(const FrameDecision& decision) noexcept {
  impl_->post_decision(decision);
}
void DdsBridge::post_pose(const FramePose& pose) noexcept { impl_->post_pose(pose); }
std::optional<DdsBatteryReading> DdsBridge::latest_battery() const { return impl_->latest_battery(); }
bool DdsBridge::pop_command(Command& out) { return impl_->pop_command(out); }
void DdsBridge::route_answers_to_runtime() { impl_->route_answers_to_runtime(); }
bool DdsBridge::pop_answer(AdaptationEvent& out) { return impl_->pop_answer(out); }
void DdsBridge::set_profile_names(std::vector<std::string> names) {
  impl_->set_profile_names(std::move(names));
}
DdsBridgeStats DdsBridge::stats() const { return impl_->stats(); }
DdsWriterStatus DdsBridge::state_writer_status() const { return impl_->state_status(); }
DdsWriterStatus DdsBridge::events_writer_status() const { return impl_->events_status(); }
bool DdsBridge::wait_for_state_readers(std::uint32_t n, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (impl_->state_status().matched < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}
const DdsBridgeOptions& DdsBridge::options() const { return impl_->options(); }

}  // namespace slamadapt::runtime
