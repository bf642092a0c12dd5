// The DDS grammar and the command sender end to end, real processes on loopback (domains
// 153..156): `slamadapt cmd pause` pauses a running `slamadapt run --domain N --dds-commands`;
// rejected commands (unknown kind, NaN target) are in the run's events.jsonl too; without
// --dds-commands a command is refused with an answer, and `run --dds` takes its domain from
// ROS_DOMAIN_ID (a bad one is refused); `echo` with nothing to hear says so after its timeout.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <functional>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_util.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using namespace slamadapt::runtime;
using namespace std::chrono_literals;
using json = nlohmann::json;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A slow real-time run of the synthetic scene (about 40 s at most), tiny SLAM volume.
std::vector<std::string> run_args(const fs::path& out, std::vector<std::string> dds_args) {
  std::vector<std::string> args = {"run", "--source",
                                   "synthetic:handheld?frames=400&width=160&height=120",
                                   "--profiles", "none", "--realtime", "--speed", "0.3",
                                   "--quiet", "--set", "volume_resolution=32", "--set",
                                   "compute_size_ratio=4", "--dds-config",
                                   slamadapt::test::dds_loopback_file(), "--out", out.string()};
  args.insert(args.end(), dds_args.begin(), dds_args.end());
  return args;
}

/// Polls `monitor` until `done` or `timeout`.
bool poll_until(DdsMonitor& monitor, const std::function<bool()>& done,
                std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    (void)monitor.poll(100ms);
  }
  return true;
}

std::vector<json> read_jsonl(const fs::path& p) {
  std::vector<json> rows;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) rows.push_back(json::parse(line, nullptr, false));
  }
  return rows;
}

TEST(RunDdsCmd, CmdPausesARunningRuntime) {
  constexpr int kDomain = 153;
  const fs::path dir = slamadapt::test::scratch_dir("run");
  DdsMonitorOptions mo;
  mo.dds = slamadapt::test::loopback_options(kDomain);
  mo.events = false;
  DdsMonitor monitor(mo);
  std::uint64_t frames_in = 0;
  bool paused = false;
  monitor.on_state([&](const RuntimeState& s) {
    frames_in = std::max<std::uint64_t>(frames_in, s.counters.frames_in);
    paused = paused || s.paused;
  });
  // --domain alone turns DDS on.
  const pid_t run = slamadapt::test::spawn_program(
      kProgram, run_args(dir / "out", {"--domain", std::to_string(kDomain), "--dds-commands"}), dir);
  ASSERT_GT(run, 0);
  ASSERT_TRUE(poll_until(monitor, [&] { return frames_in >= 5; }, 60s)) << "no state over DDS";
  EXPECT_FALSE(paused);

  const fs::path cmd_dir = dir / "cmd";
  fs::create_directories(cmd_dir);
  const pid_t cmd = slamadapt::test::spawn_program(
      kProgram, {"cmd", "pause", "--domain", std::to_string(kDomain), "--dds-config",
                 slamadapt::test::dds_loopback_file(), "--timeout", "20"},
      cmd_dir);
  EXPECT_EQ(slamadapt::test::wait_exit(cmd), 0) << slurp(cmd_dir / "stderr.txt");
  const std::string said = slurp(cmd_dir / "stdout.txt");
  EXPECT_NE(said.find("accepted: pause_gating"), std::string::npos) << said;
  EXPECT_NE(said.find("origin dds:"), std::string::npos) << said;
  EXPECT_TRUE(poll_until(monitor, [&] { return paused; }, 20s)) << "state never showed paused";

  kill(run, SIGINT);
  EXPECT_EQ(slamadapt::test::wait_exit(run), 0) << slurp(dir / "stderr.txt");
  // Commands on without security: the run said so.
  EXPECT_NE(slurp(dir / "stderr.txt").find("warning: --dds-commands without --dds-security"),
            std::string::npos)
      << slurp(dir / "stderr.txt");
}

TEST(RunDdsCmd, RejectedCommandsAreInEventsJsonlToo) {
  constexpr int kDomain = 154;
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const DdsOptions o = slamadapt::test::loopback_options(kDomain);
  DdsMonitorOptions mo;
  mo.dds = o;
  DdsMonitor monitor(mo);
  DdsCommander commander(o);
  std::map<std::uint64_t, AdaptationEvent> answers;
  bool started = false;
  monitor.on_event([&](const AdaptationEvent& e) {
    if (e.kind == EventKind::kStarted) started = true;
    if (e.kind == EventKind::kCommandAccepted || e.kind == EventKind::kCommandRejected) {
      answers[e.command_id] = e;
    }
  });
  const pid_t run = slamadapt::test::spawn_program(
      kProgram, run_args(dir / "out", {"--dds", "--domain", std::to_string(kDomain), "--dds-commands"}),
      dir);
  ASSERT_GT(run, 0);
  ASSERT_TRUE(poll_until(monitor, [&] { return started; }, 60s));
  ASSERT_TRUE(commander.wait_for_bridge(10s));
  Command c;
  c.origin = "groundstation-1";
  c.id = 11;
  commander.send(c, "explode");  // unknown kind
  c.id = 12;
  c.kind = CommandKind::kSetAteTarget;
  c.ate_target_m = std::nan("");
  commander.send(c);
  c.id = 13;
  c.kind = CommandKind::kResumeGating;
  commander.send(c);  // valid
  EXPECT_TRUE(poll_until(monitor, [&] { return answers.size() >= 3; }, 20s));
  kill(run, SIGINT);
  ASSERT_EQ(slamadapt::test::wait_exit(run), 0) << slurp(dir / "stderr.txt");

  EXPECT_EQ(answers[11].kind, EventKind::kCommandRejected);
  EXPECT_EQ(answers[12].kind, EventKind::kCommandRejected);
  EXPECT_EQ(answers[13].kind, EventKind::kCommandAccepted);
  std::map<std::uint64_t, json> logged;
  for (const json& row : read_jsonl(dir / "out" / "events.jsonl")) {
    if (row.contains("command_id")) logged[row["command_id"].get<std::uint64_t>()] = row;
  }
  ASSERT_EQ(logged.count(11), 1u) << "unknown kind not in events.jsonl";
  ASSERT_EQ(logged.count(12), 1u) << "NaN target not in events.jsonl";
  ASSERT_EQ(logged.count(13), 1u);
  EXPECT_EQ(logged[11]["kind"], "command_rejected");
  EXPECT_NE(logged[11]["reason"].get<std::string>().find("explode"), std::string::npos);
  EXPECT_EQ(logged[12]["kind"], "command_rejected");
  EXPECT_NE(logged[12]["reason"].get<std::string>().find("ate_target_m"), std::string::npos);
  EXPECT_EQ(logged[13]["kind"], "command_accepted");
  for (const std::uint64_t id : {11, 12, 13}) {
    const std::string origin = logged[id]["command_origin"];
    EXPECT_EQ(origin.rfind("dds:", 0), 0u) << origin;  // the publication, not the claim
    // One answer per command, on DDS and in the file alike.
    EXPECT_EQ(answers[id].reason, logged[id]["reason"].get<std::string>());
  }
}

TEST(RunDdsCmd, WithoutDdsCommandsACommandIsRefusedAndTheDomainComesFromRosDomainId) {
  constexpr int kDomain = 155;
  const fs::path dir = slamadapt::test::scratch_dir("run");
  DdsMonitorOptions mo;
  mo.dds = slamadapt::test::loopback_options(kDomain);
  mo.events = false;
  DdsMonitor monitor(mo);
  bool heard = false;
  monitor.on_state([&](const RuntimeState&) { heard = true; });
  setenv("ROS_DOMAIN_ID", std::to_string(kDomain).c_str(), 1);
  const pid_t run = slamadapt::test::spawn_program(kProgram, run_args(dir / "out", {"--dds"}), dir);
  unsetenv("ROS_DOMAIN_ID");
  ASSERT_GT(run, 0);
  EXPECT_TRUE(poll_until(monitor, [&] { return heard; }, 60s)) << "run --dds not on ROS_DOMAIN_ID";

  const fs::path cmd_dir = dir / "cmd";
  fs::create_directories(cmd_dir);
  const pid_t cmd = slamadapt::test::spawn_program(
      kProgram, {"cmd", "pause", "--dds-domain", std::to_string(kDomain), "--dds-config",
                 slamadapt::test::dds_loopback_file(), "--timeout", "20"},
      cmd_dir);
  EXPECT_NE(slamadapt::test::wait_exit(cmd), 0);
  const std::string err = slurp(cmd_dir / "stderr.txt");
  EXPECT_NE(err.find("rejected: commands are disabled"), std::string::npos) << err;
  kill(run, SIGINT);
  EXPECT_EQ(slamadapt::test::wait_exit(run), 0) << slurp(dir / "stderr.txt");
  EXPECT_EQ(slurp(dir / "stderr.txt").find("warning: --dds-commands"), std::string::npos);
  bool logged = false;
  for (const json& row : read_jsonl(dir / "out" / "events.jsonl")) {
    logged = logged || (row.value("kind", "") == "command_rejected" &&
                        row.value("reason", "").find("disabled") != std::string::npos);
  }
  EXPECT_TRUE(logged) << "the refusal is not in events.jsonl";
}

TEST(RunDdsCmd, EchoWithNothingToHearSaysSoAfterItsTimeout) {
  const fs::path dir = slamadapt::test::scratch_dir("echo");
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t echo = slamadapt::test::spawn_program(
      kProgram, {"echo", "state", "--domain", "156", "--ns", "nobody_here", "--dds-config",
                 slamadapt::test::dds_loopback_file(), "--timeout", "1.5"},
      dir);
  EXPECT_NE(slamadapt::test::wait_exit(echo), 0);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 1500ms);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("nothing heard on rt/nobody_here/slamadapt/state"), std::string::npos) << err;
  EXPECT_NE(err.find("domain 156"), std::string::npos) << err;
  EXPECT_NE(err.find("no publisher"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(RunDdsCmd, ABadRosDomainIdIsRefusedNamingTheVariable) {
  const fs::path dir = slamadapt::test::scratch_dir("baddomain");
  setenv("ROS_DOMAIN_ID", "7abc", 1);
  const pid_t echo = slamadapt::test::spawn_program(
      kProgram, {"echo", "state", "--dds-config", slamadapt::test::dds_loopback_file(), "--timeout", "1"},
      dir);
  unsetenv("ROS_DOMAIN_ID");
  EXPECT_NE(slamadapt::test::wait_exit(echo), 0);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("ROS_DOMAIN_ID='7abc'"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
