// Mapping between events.hpp's value types and the DDS samples (see dds_mapping.hpp).
#include "dds_mapping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include "dds_core.hpp"

namespace slamadapt::runtime::dds_detail {

namespace {

/// Parses a stable enum name by trying every value 0..255 until to_string says "unknown".
template <typename Enum>
bool parse_enum(std::string_view name, Enum& out) {
  for (int i = 0; i < 256; ++i) {
    const auto e = static_cast<Enum>(i);
    const std::string_view n = to_string(e);
    if (n == "unknown") return false;
    if (n == name) {
      out = e;
      return true;
    }
  }
  return false;
}

const char* or_empty(const char* s) { return s != nullptr ? s : ""; }

}  // namespace

void to_sample(const RuntimeState& s, StateSample& out) {
  wall_stamp(s.wall_ns, out.header.stamp.sec, out.header.stamp.nanosec);
  out.header.frame_id = dds_str("");
  out.t_s = s.t_s;
  out.active_profile = dds_str(s.active_profile.c_str());
  out.forced_profile = dds_str(s.forced_profile.c_str());
  out.tau_intensity = s.tau_I;
  out.tau_depth = s.tau_D;
  out.battery_soc = s.battery_soc;
  out.battery_fallback = s.battery_fallback;
  out.energy_used_j = s.energy_used_j;
  out.ate_target_m = s.ate_target_m;
  out.out_of_envelope = s.out_of_envelope;
  out.slam_stalled = s.slam_stalled;
  out.gating_paused = s.paused;
  out.running = s.running;
  const FrameCounters& c = s.counters;
  out.frames_in = c.frames_in;
  out.kept_by_gate = c.kept_by_gate;
  out.processed = c.processed;
  out.dropped_below_threshold = c.dropped_below_threshold;
  out.dropped_input_queue_full = c.dropped_input_queue_full;
  out.dropped_slam_queue_full = c.dropped_slam_queue_full;
  out.dropped_invalid = c.dropped_invalid;
  out.dropped_fixed_rate = c.dropped_fixed_rate;
  out.dropped_runtime_stopped = c.dropped_runtime_stopped;
  out.source_skipped = c.source_skipped;
  out.slam_failures = c.slam_failures;
  out.tracking_lost = c.tracking_lost;
  out.profile_switches = c.profile_switches;
  out.input_queue_depth = s.input_queue_depth;
  out.input_queue_capacity = s.input_queue_capacity;
  out.slam_queue_depth = s.slam_queue_depth;
  out.slam_queue_capacity = s.slam_queue_capacity;
  out.tracking_inlier_fraction = s.tracking_inlier_fraction;
  out.tracking_residual_m = s.tracking_residual_m;
  out.tracking_lost_now = s.tracking_lost;
}

void from_sample(const StateSample& in, RuntimeState& s) {
  s.wall_ns = std::int64_t(in.header.stamp.sec) * 1000000000 + std::int64_t(in.header.stamp.nanosec);
  s.t_s = in.t_s;
  s.active_profile = or_empty(in.active_profile);
  s.forced_profile = or_empty(in.forced_profile);
  s.tau_I = in.tau_intensity;
  s.tau_D = in.tau_depth;
  s.battery_soc = in.battery_soc;
  s.battery_fallback = in.battery_fallback;
  s.energy_used_j = in.energy_used_j;
  s.ate_target_m = in.ate_target_m;
  s.out_of_envelope = in.out_of_envelope;
  s.slam_stalled = in.slam_stalled;
  s.paused = in.gating_paused;
  s.running = in.running;
  FrameCounters& c = s.counters;
  c.frames_in = in.frames_in;
  c.kept_by_gate = in.kept_by_gate;
  c.processed = in.processed;
  c.dropped_below_threshold = in.dropped_below_threshold;
  c.dropped_input_queue_full = in.dropped_input_queue_full;
  c.dropped_slam_queue_full = in.dropped_slam_queue_full;
  c.dropped_invalid = in.dropped_invalid;
  c.dropped_fixed_rate = in.dropped_fixed_rate;
  c.dropped_runtime_stopped = in.dropped_runtime_stopped;
  c.source_skipped = in.source_skipped;
  c.slam_failures = in.slam_failures;
  c.tracking_lost = in.tracking_lost;
  c.profile_switches = in.profile_switches;
  s.input_queue_depth = in.input_queue_depth;
  s.input_queue_capacity = in.input_queue_capacity;
  s.slam_queue_depth = in.slam_queue_depth;
  s.slam_queue_capacity = in.slam_queue_capacity;
  s.tracking_inlier_fraction = in.tracking_inlier_fraction;
  s.tracking_residual_m = in.tracking_residual_m;
  s.tracking_lost = in.tracking_lost_now;
}

void to_sample(const AdaptationEvent& e, std::uint64_t sequence_number, EventSample& out) {
  wall_stamp(e.wall_ns, out.header.stamp.sec, out.header.stamp.nanosec);
  out.header.frame_id = dds_str("");
  out.sequence_number = sequence_number;
  out.kind = dds_str(to_string(e.kind).data());  // to_string's views are NUL-terminated literals
  out.t_s = e.t_s;
  out.frame_index = e.frame_index;
  out.from_profile = dds_str(e.from_profile);
  out.to_profile = dds_str(e.to_profile);
  out.reason = dds_str(e.reason);
  out.divergence_intensity = e.delta_I;
  out.divergence_depth = e.delta_D;
  out.bound_intensity = e.bound_I;
  out.bound_depth = e.bound_D;
  out.apply_cost = dds_str(e.apply_cost);
  const bool is_command =
      e.kind == EventKind::kCommandAccepted || e.kind == EventKind::kCommandRejected;
  out.command = dds_str(is_command ? to_string(e.command).data() : "");
  out.command_id = e.command_id;
  out.command_origin = dds_str(e.command_origin);
}

void from_sample(const EventSample& in, AdaptationEvent& e) {
  e.wall_ns = std::int64_t(in.header.stamp.sec) * 1000000000 + std::int64_t(in.header.stamp.nanosec);
  e.sequence = in.sequence_number;
  if (!parse_enum(or_empty(in.kind), e.kind)) e.kind = EventKind::kStarted;
  e.t_s = in.t_s;
  e.frame_index = in.frame_index;
  e.from_profile = or_empty(in.from_profile);
  e.to_profile = or_empty(in.to_profile);
  e.reason = or_empty(in.reason);
  e.delta_I = in.divergence_intensity;
  e.delta_D = in.divergence_depth;
  e.bound_I = in.bound_intensity;
  e.bound_D = in.bound_depth;
  e.apply_cost = or_empty(in.apply_cost);
  if (!parse_command_kind(or_empty(in.command), e.command)) e.command = CommandKind::kReleaseProfile;
  e.command_id = in.command_id;
  e.command_origin = or_empty(in.command_origin);
}

void to_sample(const FrameDecision& d, DecisionSample& out) {
  seconds_stamp(d.t_s, out.header.stamp.sec, out.header.stamp.nanosec);
  out.header.frame_id = dds_str("");
  out.frame_index = d.index;
  out.sequence_number = d.sequence;
  out.kept = d.kept;
  out.reason = dds_str(to_string(d.reason).data());
  out.divergence_intensity = d.delta_I;
  out.divergence_depth = d.delta_D;
  out.divergence_intensity_consecutive = d.delta_I_consecutive;
  out.divergence_depth_consecutive = d.delta_D_consecutive;
  out.tau_intensity = d.tau_I;
  out.tau_depth = d.tau_D;
  out.battery_soc = d.battery_soc;
  out.profile = dds_str(d.active_profile.c_str());
  out.decision_latency_ms = d.decision_latency_ms;
  out.gate_measure = d.gate_measure;
  out.gate_tau = d.gate_tau;
  out.keep_fraction = d.keep_fraction;
}

void from_sample(const DecisionSample& in, FrameDecision& d) {
  d.t_s = stamp_seconds(in.header.stamp.sec, in.header.stamp.nanosec);
  d.index = in.frame_index;
  d.sequence = in.sequence_number;
  d.kept = in.kept;
  if (!parse_enum(or_empty(in.reason), d.reason)) d.reason = DecisionReason::kInvalidFrame;
  d.delta_I = in.divergence_intensity;
  d.delta_D = in.divergence_depth;
  d.delta_I_consecutive = in.divergence_intensity_consecutive;
  d.delta_D_consecutive = in.divergence_depth_consecutive;
  d.tau_I = in.tau_intensity;
  d.tau_D = in.tau_depth;
  d.battery_soc = in.battery_soc;
  d.active_profile = or_empty(in.profile);
  d.decision_latency_ms = in.decision_latency_ms;
  d.gate_measure = in.gate_measure;
  d.gate_tau = in.gate_tau;
  d.keep_fraction = in.keep_fraction;
}

void from_sample(const CommandSample& in, ParsedCommand& out) {
  // Each field cut at kMaxCommandFieldBytes (strnlen: a 1 MB field is not even scanned whole).
  const auto bounded = [&out](const char* text, const char* field) {
    const char* s = or_empty(text);
    const std::size_t n = strnlen(s, kMaxCommandFieldBytes + 1);
    if (n > kMaxCommandFieldBytes && out.too_long.empty()) {
      out.too_long = std::string("field '") + field + "' is longer than " +
                     std::to_string(kMaxCommandFieldBytes) + " bytes";
    }
    return std::string(s, std::min(n, kMaxCommandFieldBytes));
  };
  out.kind_name = bounded(in.kind, "kind");
  out.kind_known = parse_command_kind(out.kind_name, out.command.kind);
  out.command.profile = bounded(in.profile, "profile");
  out.command.ate_target_m = in.ate_target_m;
  out.command.origin = bounded(in.origin, "origin");
  out.command.id = in.command_id;
}

void to_sample(const Command& c, CommandSample& out) {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  wall_stamp(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count(),
             out.header.stamp.sec, out.header.stamp.nanosec);
  out.header.frame_id = dds_str("");
  out.command_id = c.id;
  out.kind = dds_str(to_string(c.kind).data());
  out.profile = dds_str(c.profile);
  out.ate_target_m = c.ate_target_m;
  out.origin = dds_str(c.origin);
}

bool to_reading(const Ros2BatterySample& in, DdsBatteryReading& out, std::string& problem) {
  out = DdsBatteryReading{};
  out.layout = BatteryInput::kRos2BatteryState;
  out.stamp_s = stamp_seconds(in.header.stamp.sec, in.header.stamp.nanosec);
  out.voltage_v = std::isfinite(in.voltage) ? double(in.voltage) : kNotComputed;
  if (!in.present) return true;  // no battery: soc unknown
  const double p = in.percentage;
  if (std::isnan(p)) {
    if (std::isfinite(in.charge) && std::isfinite(in.capacity) && in.capacity > 0.0f &&
        in.charge >= 0.0f && in.charge <= in.capacity) {
      out.soc = double(in.charge) / double(in.capacity);
    }
    return true;
  }
  if (!(p >= 0.0 && p <= 1.0)) {
    problem = "sensor_msgs/BatteryState.percentage must be in [0, 1] or NaN (unknown), got " +
              std::to_string(p);
    return false;
  }
  out.soc = p;
  return true;
}

bool to_reading(const Px4BatterySample& in, DdsBatteryReading& out, std::string& problem) {
  out = DdsBatteryReading{};
  out.layout = BatteryInput::kPx4BatteryStatus;
  out.stamp_s = double(in.timestamp) * 1e-6;
  out.voltage_v = (std::isfinite(in.voltage_v) && in.voltage_v > 0.0f) ? double(in.voltage_v)
                                                                       : kNotComputed;
  if (!in.connected) return true;
  const double r = in.remaining;
  if (r == -1.0 || std::isnan(r)) return true;  // PX4: -1 = unknown
  if (!(r >= 0.0 && r <= 1.0)) {
    problem = "px4_msgs/BatteryStatus.remaining must be in [0, 1] or -1 (unknown), got " +
              std::to_string(r);
    return false;
  }
  out.soc = r;
  return true;
}

}  // namespace slamadapt::runtime::dds_detail
