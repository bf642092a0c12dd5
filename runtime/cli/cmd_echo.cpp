// `slamadapt echo [state|events|frames]`: subscribe to a runtime's DDS topics and print one JSON
// object per sample (JSON lines), e.g.
//   slamadapt echo state --domain 7 --ns robot1 --dds-config dds.xml
//   slamadapt echo events --count 10 --timeout 30
// `frames` are the per-frame decisions (rt/<ns>/slamadapt/decisions). The DDS options are those of
// `run` (dds_options.hpp; `--config` is the old spelling of `--dds-config`). Exits 0 after --count
// samples or at --timeout (0: never) once something was heard; non-zero with a one-line reason on
// bad options, or when nothing at all was heard by the timeout (saying whether any publisher of
// the topic was discovered).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "dds_options.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"

namespace slamadapt::cli {

namespace {

using nlohmann::json;
using namespace slamadapt::runtime;

/// JSON has no NaN/inf: those become null.
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json to_json(const RuntimeState& s) {
  const FrameCounters& c = s.counters;
  return {{"topic", "state"},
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
}

json to_json(const AdaptationEvent& e) {
  json j = {{"topic", "events"},
            {"sequence", e.sequence},
            {"kind", std::string(to_string(e.kind))},
            {"wall_ns", e.wall_ns},
            {"t_s", num(e.t_s)},
            {"frame_index", e.frame_index},
            {"from_profile", e.from_profile},
            {"to_profile", e.to_profile},
            {"reason", e.reason},
            {"delta_I", num(e.delta_I)},
            {"delta_D", num(e.delta_D)},
            {"bound_I", num(e.bound_I)},
            {"bound_D", num(e.bound_D)},
            {"apply_cost", e.apply_cost}};
  if (e.kind == EventKind::kCommandAccepted || e.kind == EventKind::kCommandRejected) {
    j["command"] = std::string(to_string(e.command));
    j["command_id"] = e.command_id;
    j["command_origin"] = e.command_origin;
  }
  return j;
}

json to_json(const FrameDecision& d) {
  return {{"topic", "frames"},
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
}

struct EchoArgs {
  std::string what = "state";
  DdsCliOptions dds;
  long count = 0;
  double timeout_s = 0.0;
};

void run_echo(const EchoArgs& a) {
  DdsMonitorOptions mo;
  mo.dds = a.dds.resolve();
  mo.state = a.what == "state";
  mo.events = a.what == "events";
  mo.decisions = a.what == "frames";
  DdsMonitor monitor(mo);
  long printed = 0;
  const auto print = [&](const json& j) {
    std::printf("%s\n", j.dump().c_str());
    std::fflush(stdout);
    ++printed;
  };
  monitor.on_state([&](const RuntimeState& s) { print(to_json(s)); });
  monitor.on_event([&](const AdaptationEvent& e) { print(to_json(e)); });
  monitor.on_decision([&](const FrameDecision& d) { print(to_json(d)); });
  const auto start = std::chrono::steady_clock::now();
  while (a.count == 0 || printed < a.count) {
    monitor.poll(std::chrono::milliseconds(100));
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (a.timeout_s > 0.0 && elapsed >= a.timeout_s) break;
  }
  if (printed == 0) {
    const DdsReaderStatus st =
        a.what == "state" ? monitor.state_reader_status() : monitor.events_reader_status();
    const std::string leaf = a.what == "frames" ? "decisions" : a.what;
    std::string why = a.what == "frames" ? std::string()
                      : st.matched_total == 0
                          ? " (no publisher of it was discovered: is `slamadapt run --dds` running "
                            "on this domain and namespace, with the same --dds-config?)"
                          : " (" + std::to_string(st.matched_total) +
                                " publisher(s) discovered, none sent anything)";
    throw std::runtime_error("echo: nothing heard on " + mo.dds.topic(leaf) + " (" +
                             a.dds.describe() + ") in " + seconds_text(a.timeout_s) + why);
  }
}

}  // namespace

void add_echo_command(CLI::App& app) {
  auto args = std::make_shared<EchoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "echo", "Subscribe to a runtime's DDS topics and print JSON lines (state, events, frames)");
  cmd->add_option("what", args->what, "state | events | frames (per-frame decisions)")
      ->check(CLI::IsMember({"state", "events", "frames"}))
      ->capture_default_str();
  add_dds_options(cmd, args->dds, false, "monitor");
  cmd->add_option("--config", args->dds.config, "Old spelling of --dds-config")
      ->check(CLI::ExistingFile);
  cmd->add_option("--count", args->count, "exit after this many samples (0: never)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--timeout", args->timeout_s, "exit after this many seconds (0: never)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([args] { run_echo(*args); });
}

}  // namespace slamadapt::cli
