// The DDS bridge's inputs, taken on its DDS thread: commands (origin, rate limit, validation and
// the answer to each) and battery samples.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "dds_bridge_impl.hpp"
#include "dds_core.hpp"
#include "dds_mapping.hpp"
#include "slamadapt/runtime/core/queue.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"

namespace slamadapt::runtime {

using namespace dds_detail;

namespace {

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

CommandResult validate_dds_command(const Command& command,
                                   const std::vector<std::string>& profile_names) {
  if (command.kind == CommandKind::kSetAteTarget && std::isinf(command.ate_target_m) &&
      command.ate_target_m < 0.0) {
    return {false, "set_ate_target: field 'ate_target_m' must be > 0 (metres) or +inf, got -inf"};
  }
  if (command.kind != CommandKind::kForceProfile && !command.profile.empty()) {
    return {false, std::string(to_string(command.kind)) +
                       ": field 'profile' must be empty for this kind, got '" + command.profile +
                       "'"};
  }
  return validate(command, profile_names);
}

void DdsBridge::Impl::answer(const Command& c, const std::string& kind_name,
                             const CommandResult& r) {
  const bool routed = route_answers_.load();
  if (routed && r.accepted) return;  // the runtime answers when it applies the command
  AdaptationEvent e;
  e.kind = r.accepted ? EventKind::kCommandAccepted : EventKind::kCommandRejected;
  e.wall_ns = wall_now_ns();
  e.reason = r.accepted ? "accepted " + kind_name + "; applied at the next frame boundary"
                        : r.reason;
  e.command = c.kind;
  e.command_id = c.id;
  e.command_origin = c.origin;
  e.to_profile = c.kind == CommandKind::kForceProfile ? c.profile : std::string();
  if (routed) {
    if (answers_.try_push(AdaptationEvent(e))) return;
    const std::lock_guard lock(in_mutex_);
    ++in_stats_.answers_not_routed;
  }
  write_event(e);
}

/// "dds:<participant GUID>" of the writer of a sample: who sent it, as DDS discovery knows it
/// (with DDS Security, a participant that authenticated). Cyclone 0.10's C API does not expose
/// the authenticated certificate subject, so the GUID is the origin in both cases.
std::string DdsBridge::Impl::origin_of(dds_instance_handle_t publication) {
  if (const auto it = origins_.find(publication); it != origins_.end()) return it->second;
  std::string origin = "dds:unknown-publication";
  if (dds_builtintopic_endpoint_t* ep =
          dds_get_matched_publication_data(commands_reader_.get(), publication)) {
    char hex[40];
    const auto* g = ep->participant_key.v;
    std::snprintf(hex, sizeof hex, "%02x%02x%02x%02x.%02x%02x%02x%02x.%02x%02x%02x%02x.%02x%02x%02x%02x",
                  g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8], g[9], g[10], g[11],
                  g[12], g[13], g[14], g[15]);
    origin = std::string("dds:").append(hex);
    dds_builtintopic_free_endpoint(ep);
    if (origins_.size() > 1024) origins_.clear();  // writers come and go; bound the cache
    origins_.emplace(publication, origin);
  }
  return origin;
}

/// Token bucket: false when the command is over the rate limit.
bool DdsBridge::Impl::take_command_token() {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - tokens_refilled_).count();
  tokens_refilled_ = now;
  command_tokens_ = std::min<double>(options_.command_burst,
                                     command_tokens_ + elapsed_s * options_.command_rate_hz);
  if (command_tokens_ < 1.0) return false;
  command_tokens_ -= 1.0;
  return true;
}

void DdsBridge::Impl::take_commands() {
  constexpr int kBatch = 16;
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  while (true) {
    const dds_return_t n = dds_take(commands_reader_.get(), samples, infos, kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      ParsedCommand parsed;
      from_sample(*static_cast<const CommandSample*>(samples[i]), parsed);
      const std::string claimed = parsed.command.origin;
      parsed.command.origin = origin_of(infos[i].publication_handle);
      if (!claimed.empty()) parsed.command.origin.append(" (claims '").append(claimed).append("')");
      handle_command(parsed);
    }
    dds_return_loan(commands_reader_.get(), samples, n);
  }
}

void DdsBridge::Impl::handle_command(ParsedCommand& parsed) {
  CommandResult result;
  std::vector<std::string> names;
  {
    const std::lock_guard lock(in_mutex_);
    ++in_stats_.commands_received;
    names = options_.profile_names;
  }
  bool rate_limited = false;
  if (!options_.accept_commands) {
    result = {false, "commands are disabled by configuration (accept_commands = false; "
                     "slamadapt run --dds-commands)"};
  } else if (!take_command_token()) {
    rate_limited = true;
    char limit[96];
    std::snprintf(limit, sizeof limit, "rate limited: more than %d commands at once or %.4g per second",
                  options_.command_burst, options_.command_rate_hz);
    result = {false, limit};
  } else if (!parsed.too_long.empty()) {
    result = {false, parsed.too_long + " (each string field of a command is cut there)"};
  } else if (!parsed.kind_known) {
    result = {false, "field 'kind': unknown command '" + parsed.kind_name +
                         "' (known: force_profile, release_profile, set_ate_target, "
                         "pause_gating, resume_gating)"};
  } else {
    result = validate_dds_command(parsed.command, names);
  }
  if (result.accepted) {
    if (!commands_.try_push(Command(parsed.command))) {
      result = {false, "dropped: queue full (" +
                           std::to_string(options_.command_queue_capacity) +
                           " commands waiting for the runtime)"};
    }
  }
  {
    const std::lock_guard lock(in_mutex_);
    ++(result.accepted ? in_stats_.commands_accepted : in_stats_.commands_rejected);
    if (rate_limited) ++in_stats_.commands_rate_limited;
  }
  answer(parsed.command, parsed.kind_known ? std::string(to_string(parsed.command.kind))
                                           : parsed.kind_name,
         result);
}

template <typename Sample>
void DdsBridge::Impl::take_battery_as() {
  constexpr int kBatch = 8;
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  while (true) {
    const dds_return_t n = dds_take(battery_reader_.get(), samples, infos, kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      DdsBatteryReading reading;
      std::string problem;
      const bool ok = to_reading(*static_cast<const Sample*>(samples[i]), reading, problem);
      reading.received_wall_ns = wall_now_ns();
      const std::lock_guard lock(in_mutex_);
      ++in_stats_.battery_samples;
      if (ok) {
        battery_ = reading;
      } else {
        ++in_stats_.battery_invalid;
        in_stats_.last_battery_problem = problem;
      }
    }
    dds_return_loan(battery_reader_.get(), samples, n);
  }
}

void DdsBridge::Impl::take_battery() {
  if (options_.battery == BatteryInput::kRos2BatteryState) take_battery_as<Ros2BatterySample>();
  if (options_.battery == BatteryInput::kPx4BatteryStatus) take_battery_as<Px4BatterySample>();
}

}  // namespace slamadapt::runtime
