// `slamadapt cmd pause|resume|force PROFILE|release|targets --ate M`: send one command to a
// running runtime over DDS and print its answer, e.g.
//   slamadapt cmd pause --domain 7 --ns robot1
//   slamadapt cmd force accurate --domain 7
//   slamadapt cmd targets --ate 0.05 --domain 7      (--ate inf: no target)
// The runtime must take commands (`slamadapt run --dds-commands`). Exits 0 when the command was
// accepted; non-zero with the runtime's reason when it was rejected, or when no runtime's command
// reader was found or no answer came within --timeout.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "dds_options.hpp"
#include "number_option.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"

namespace slamadapt::cli {

namespace {

using namespace slamadapt::runtime;

struct CmdArgs {
  std::string what;
  std::string profile;
  std::string ate;  ///< targets: metres, or "inf" / "none"
  double timeout_s = 10.0;
  DdsCliOptions dds;
};

Command make_command(const CmdArgs& a) {
  Command c;
  if (a.what != "force" && !a.profile.empty()) {
    throw std::invalid_argument("cmd " + a.what + ": takes no PROFILE (got '" + a.profile + "')");
  }
  if (a.what != "targets" && !a.ate.empty()) {
    throw std::invalid_argument("cmd " + a.what + ": --ate belongs to 'cmd targets'");
  }
  if (a.what == "pause") {
    c.kind = CommandKind::kPauseGating;
  } else if (a.what == "resume") {
    c.kind = CommandKind::kResumeGating;
  } else if (a.what == "release") {
    c.kind = CommandKind::kReleaseProfile;
  } else if (a.what == "force") {
    if (a.profile.empty()) throw std::invalid_argument("cmd force: needs a PROFILE name");
    c.kind = CommandKind::kForceProfile;
    c.profile = a.profile;
  } else if (a.what == "targets") {
    if (a.ate.empty()) throw std::invalid_argument("cmd targets: needs --ate METRES (or inf)");
    c.kind = CommandKind::kSetAteTarget;
    if (a.ate == "inf" || a.ate == "none") {
      c.ate_target_m = std::numeric_limits<double>::infinity();
    } else {
      const std::optional<double> v = to_number(a.ate);
      if (!v || !(*v > 0.0) || !std::isfinite(*v)) {
        throw std::invalid_argument("cmd targets --ate '" + a.ate +
                                    "': must be a number of metres > 0, or inf (no target)");
      }
      c.ate_target_m = *v;
    }
  } else {
    throw std::invalid_argument("cmd: unknown command '" + a.what +
                                "' (known: pause, resume, force, release, targets)");
  }
  // The answer is matched by id; a random one cannot collide with another sender's.
  std::random_device rd;
  c.id = (std::uint64_t(rd()) << 32) ^ rd();
  c.origin = "slamadapt cmd";
  return c;
}

void run_cmd(const CmdArgs& a) {
  const Command c = make_command(a);
  const DdsOptions o = a.dds.resolve();
  DdsMonitorOptions mo;
  mo.dds = o;
  mo.state = false;
  DdsMonitor monitor(mo);
  DdsCommander commander(o);
  const auto timeout = std::chrono::milliseconds(static_cast<long>(a.timeout_s * 1000.0));
  const auto start = std::chrono::steady_clock::now();
  if (!commander.wait_for_bridge(timeout)) {
    throw std::runtime_error("cmd: no runtime takes commands on " + a.dds.describe() + " (waited " +
                             seconds_text(a.timeout_s) + "); is `slamadapt run --dds-commands` running there?");
  }
  // The answer is an event: be matched to the events writer before sending, or it may pass by.
  while (monitor.events_reader_status().matched == 0 &&
         std::chrono::steady_clock::now() - start < timeout) {
    monitor.poll(std::chrono::milliseconds(20));
  }
  bool answered = false;
  AdaptationEvent answer;
  monitor.on_event([&](const AdaptationEvent& e) {
    const bool is_answer =
        e.kind == EventKind::kCommandAccepted || e.kind == EventKind::kCommandRejected;
    if (is_answer && e.command_id == c.id && !answered) {
      answer = e;
      answered = true;
    }
  });
  commander.send(c);
  while (!answered && std::chrono::steady_clock::now() - start < timeout) {
    monitor.poll(std::chrono::milliseconds(50));
  }
  if (!answered) {
    throw std::runtime_error("cmd " + a.what + ": sent, but no answer within " +
                             seconds_text(a.timeout_s) + " on " + a.dds.describe());
  }
  if (answer.kind == EventKind::kCommandRejected) {
    throw std::runtime_error("cmd " + a.what + ": rejected: " + answer.reason);
  }
  std::printf("accepted: %s (id %llu, origin %s)\n", std::string(to_string(c.kind)).c_str(),
              static_cast<unsigned long long>(c.id), answer.command_origin.c_str());
}

}  // namespace

void add_cmd_command(CLI::App& app) {
  auto args = std::make_shared<CmdArgs>();
  CLI::App* cmd = app.add_subcommand(
      "cmd",
      "Send a command to a running runtime over DDS (it must run with --dds-commands) and print "
      "the answer");
  cmd->add_option("what", args->what, "pause | resume | force PROFILE | release | targets --ate M")
      ->required()
      ->check(CLI::IsMember({"pause", "resume", "force", "release", "targets"}));
  cmd->add_option("profile", args->profile, "force: the profile's name as in the profile file");
  cmd->add_option("--ate", args->ate, "targets: maximum ATE in metres, or inf (no target)");
  add_number(cmd, "--timeout", args->timeout_s, kTimeoutRule,
             "seconds to wait for the runtime and for its answer");
  add_dds_options(cmd, args->dds, false, "controller");
  cmd->callback([args] { run_cmd(*args); });
}

}  // namespace slamadapt::cli
