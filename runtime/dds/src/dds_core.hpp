// Internal: a small C++ layer over Cyclone DDS 0.10's C API. Owned entities (RAII, move-only),
// QoS builders, return codes checked and turned into DdsError with dds_strretcode's message, and
// participants on an explicit domain with an explicit configuration.
//
// Thread-safety: Cyclone's entity calls are thread-safe; these wrappers add no state of their own
// except the process-wide domain registry (guarded by a mutex).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "slamadapt/runtime/dds/dds.hpp"

namespace slamadapt::runtime::dds_detail {

/// Throws DdsError("<what>: <dds_strretcode(rc)>") when rc < 0; returns rc otherwise.
dds_return_t check(dds_return_t rc, std::string_view what);

/// Owns one DDS entity; deletes it (and its children) on destruction. Deleting an entity whose
/// parent is already gone is harmless (Cyclone answers "already deleted", which is ignored).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  ~Entity() { reset(); }
  void reset() {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }
  [[nodiscard]] dds_entity_t get() const { return handle_; }
  [[nodiscard]] explicit operator bool() const { return handle_ > 0; }

 private:
  dds_entity_t handle_ = 0;
};

/// Creates an entity from the result of a dds_create_* call, throwing with `what` on failure.
Entity make_entity(dds_entity_t result, std::string_view what);

/// Owned dds_qos_t with chainable setters.
class Qos {
 public:
  Qos();
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  ~Qos();
  Qos& reliable(dds_duration_t max_blocking = DDS_MSECS(100));
  Qos& best_effort();
  Qos& transient_local();
  Qos& volatile_durability();
  Qos& keep_last(int depth);
  Qos& keep_all();
  /// Durability-service history (Cyclone serves late joiners of transient-local writers from it).
  Qos& durability_service_keep_last(int depth);
  Qos& property(const std::string& name, const std::string& value);
  [[nodiscard]] const dds_qos_t* get() const { return qos_; }
  [[nodiscard]] dds_qos_t* get() { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// The QoS of each slamadapt topic (docs/dds.md lists them). Readers and writers of a topic use
/// the same function, so they always match.
void set_state_qos(Qos& q);                  ///< reliable, transient-local, keep-last 1 (+ service)
void set_events_qos(Qos& q, int depth);      ///< reliable, transient-local, keep-last depth
void set_decisions_qos(Qos& q, int depth);   ///< best-effort, volatile, keep-last depth
void set_commands_qos(Qos& q);               ///< reliable, volatile, keep-all
/// pose and odom: ROS 2 sensor-data QoS (best-effort, volatile, keep-last 5).
void set_pose_qos(Qos& q);
/// rt/tf: tf2_ros's dynamic broadcaster QoS (reliable, volatile, keep-last 100).
void set_tf_qos(Qos& q);
/// Readers of other people's sensor topics (battery, images): best-effort matches both reliable
/// and best-effort writers, volatile matches both durabilities.
void set_sensor_reader_qos(Qos& q, int depth);

/// A participant on `options.domain_id` with `options`' configuration (and security properties).
/// The first participant of a domain in the process creates the domain with the configuration;
/// later ones share it (the domain entity lives while any of them does).
class Participant {
 public:
  explicit Participant(const DdsOptions& options);
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  ~Participant();
  [[nodiscard]] dds_entity_t get() const { return participant_.get(); }
  [[nodiscard]] const DdsOptions& options() const { return options_; }

 private:
  DdsOptions options_;
  std::shared_ptr<void> domain_;  ///< keeps the process's domain entity alive
  Entity participant_;
};

/// A topic with its reader or writer; `T` is the idlc-generated C struct.
Entity create_topic(const Participant& p, const dds_topic_descriptor_t* desc,
                    const std::string& name);

/// Matched-publication / matched-subscription counts and incompatible-QoS counters, as read from
/// the entity's status (used by tests and diagnostics).
struct MatchStatus {
  std::uint32_t current_count = 0;
  std::uint32_t total_count = 0;
  std::uint32_t incompatible_qos_count = 0;
  std::uint32_t last_incompatible_policy_id = 0;
};
[[nodiscard]] MatchStatus writer_match_status(dds_entity_t writer);
[[nodiscard]] MatchStatus reader_match_status(dds_entity_t reader);

/// Wall clock as a ROS 2 Time (sec, nanosec).
void wall_stamp(std::int64_t wall_ns, std::int32_t& sec, std::uint32_t& nanosec);
/// Source time (seconds, double) as a ROS 2 Time; negative or non-finite times give 0.
void seconds_stamp(double t_s, std::int32_t& sec, std::uint32_t& nanosec);
[[nodiscard]] double stamp_seconds(std::int32_t sec, std::uint32_t nanosec);

/// Strings for DDS samples: idlc's structs take `char*`; Cyclone does not write through them.
inline char* dds_str(const std::string& s) { return const_cast<char*>(s.c_str()); }
inline char* dds_str(const char* s) { return const_cast<char*>(s); }

}  // namespace slamadapt::runtime::dds_detail
