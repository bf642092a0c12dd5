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
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "dds_options.hpp"
#include "number_option.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "slamadapt/runtime/report/json_forms.hpp"

namespace slamadapt::cli {

namespace {

using namespace slamadapt::runtime;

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
  const auto print = [&](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    ++printed;
  };
  monitor.on_state([&](const RuntimeState& s) { print(state_json(s)); });
  monitor.on_event([&](const AdaptationEvent& e) { print(event_json(e)); });
  monitor.on_decision([&](const FrameDecision& d) { print(decision_json(d)); });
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
  add_number(cmd, "--count", args->count, NumberRule::integer_from(0),
             "exit after this many samples (0: never)");
  add_number(cmd, "--timeout", args->timeout_s, NumberRule::in(0.0, kTimeoutRule.max),
             "exit after this many seconds (0: never)");
  cmd->callback([args] { run_echo(*args); });
}

}  // namespace slamadapt::cli
