#include "slamadapt/runtime/report/json_forms.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

namespace slamadapt::runtime {
namespace {

using nlohmann::json;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

std::string event_json(const AdaptationEvent& e) {
  json j = {{"schema_version", kEventSchemaVersion},
            {"sequence", e.sequence},
            {"kind", std::string(to_string(e.kind))},
            {"t_s", num(e.t_s)},
            {"frame_index", e.frame_index},
            {"wall_ns", e.wall_ns},
            {"reason", e.reason}};
  if (!e.from_profile.empty()) j["from_profile"] = e.from_profile;
  if (!e.to_profile.empty()) j["to_profile"] = e.to_profile;
  if (!std::isnan(e.delta_I) || !std::isnan(e.delta_D)) {
    j["divergence"] = {{"intensity", num(e.delta_I)}, {"depth", num(e.delta_D)}};
  }
  if (!std::isnan(e.bound_I) || !std::isnan(e.bound_D)) {
    j["bound"] = {{"intensity", num(e.bound_I)}, {"depth", num(e.bound_D)}};
  }
  if (!e.apply_cost.empty()) j["apply_cost"] = e.apply_cost;
  if (e.kind == EventKind::kCommandAccepted || e.kind == EventKind::kCommandRejected) {
    j["command"] = std::string(to_string(e.command));
    j["command_id"] = e.command_id;
    j["command_origin"] = e.command_origin;
  }
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string state_json(const RuntimeState& s) {
  const FrameCounters& c = s.counters;
  const json j = {
      {"topic", "state"},
      {"wall_ns", s.wall_ns},
      {"t_s", num(s.t_s)},
      {"active_profile", s.active_profile.str()},
      {"forced_profile", s.forced_profile.str()},
      {"tau_I", num(s.tau_I)},
      {"tau_D", num(s.tau_D)},
      {"battery_soc", num(s.battery_soc)},
      {"battery_fallback", s.battery_fallback},
      {"energy_used_j", num(s.energy_used_j)},
      {"ate_target_m", num(s.ate_target_m)},
      {"out_of_envelope", s.out_of_envelope},
      {"slam_stalled", s.slam_stalled},
      {"tracking", {{"inlier_fraction", num(s.tracking_inlier_fraction)},
                    {"residual_m", num(s.tracking_residual_m)},
                    {"lost", s.tracking_lost}}},
      {"paused", s.paused},
      {"running", s.running},
      {"counters",
       {{"frames_in", c.frames_in},
        {"kept_by_gate", c.kept_by_gate},
        {"processed", c.processed},
        {"dropped_below_threshold", c.dropped_below_threshold},
        {"dropped_input_queue_full", c.dropped_input_queue_full},
        {"dropped_slam_queue_full", c.dropped_slam_queue_full},
        {"dropped_invalid", c.dropped_invalid},
        {"dropped_fixed_rate", c.dropped_fixed_rate},
        {"dropped_runtime_stopped", c.dropped_runtime_stopped},
        {"source_skipped", c.source_skipped},
        {"slam_failures", c.slam_failures},
        {"tracking_lost", c.tracking_lost},
        {"profile_switches", c.profile_switches}}},
      {"input_queue", {s.input_queue_depth, s.input_queue_capacity}},
      {"slam_queue", {s.slam_queue_depth, s.slam_queue_capacity}}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string decision_json(const FrameDecision& d) {
  const json j = {{"topic", "frames"},
                  {"t_s", num(d.t_s)},
                  {"index", d.index},
                  {"sequence", d.sequence},
                  {"kept", d.kept},
                  {"reason", std::string(to_string(d.reason))},
                  {"delta_I", num(d.delta_I)},
                  {"delta_D", num(d.delta_D)},
                  {"tau_I", num(d.tau_I)},
                  {"tau_D", num(d.tau_D)},
                  {"battery_soc", num(d.battery_soc)},
                  {"profile", d.active_profile.str()},
                  {"decision_latency_ms", num(d.decision_latency_ms)}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace slamadapt::runtime
