// `slamadapt run` as a real process under the faults of issue 15 ("Faults"): a SLAM plugin (a real
// shared library, loaded through `--pipeline plugin:`) that throws, fails, stalls or returns NaN
// poses; DDS peers (other processes) that come and go while the run publishes; a DDS battery
// publisher that disappears; a sysfs battery folder deleted mid-run. Each time the run must go on,
// say so in events.jsonl, end with exit 0 and lose no output (a frames.csv row for every frame in,
// a trajectory without NaN, every file parsing).
//
// SLAM is the fault plugin (slam/plugins/testing/fault_plugin.cpp), which costs nothing per frame,
// so that the tests measure the runtime and not a tracker. DDS: loopback only
// (tests/support/dds_loopback.xml) on this file's own domain, 171.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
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
using namespace std::chrono_literals;
using slamadapt::test::ChildProcess;
using slamadapt::test::env_int;
using slamadapt::test::loopback_options;

constexpr int kDomain = 171;  // this file's own domain
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
const std::string kPlugin = std::string("plugin:") + SLAMADAPT_TEST_FAULT_PLUGIN;

// ---- child roles: DDS peers in processes of their own ------------------------------------------

void emit(const nlohmann::json& j) {
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

/// Subscribes to the runtime's state and events; says "state" at the first state sample, then
/// stays until it has seen DDS_STATES states (or 20 s) and leaves (deleting its participant).
int monitor_role() {
  slamadapt::runtime::DdsMonitorOptions mo;
  mo.dds = loopback_options(env_int("DDS_DOMAIN", 0), "faults");
  slamadapt::runtime::DdsMonitor monitor(mo);
  int states = 0;
  monitor.on_state([&](const slamadapt::runtime::RuntimeState&) {
    if (states++ == 0) emit({{"seen", "state"}});
  });
  const int wanted = env_int("DDS_STATES", 5);
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (states < wanted && std::chrono::steady_clock::now() < until) monitor.poll(50ms);
  emit({{"states", states}});
  return 0;
}

/// Publishes a battery state of charge of 0.8 every 100 ms until killed.
int battery_role() {
  const auto o = loopback_options(env_int("DDS_DOMAIN", 0), "faults");
  slamadapt::runtime::DdsBatteryPublisher pub(o, slamadapt::runtime::BatteryInput::kRos2BatteryState);
  if (!pub.wait_for_reader(20s)) {
    emit({{"error", "no reader"}});
    return 1;
  }
  for (int i = 0;; ++i) {
    slamadapt::runtime::BatterySample s;
    s.soc = 0.8;
    s.voltage_v = 15.2;
    s.stamp_s = 0.1 * i;
    pub.publish(s);
    if (i == 0) emit({{"sent", 0.8}});
    std::this_thread::sleep_for(100ms);
  }
}

SLAMADAPT_DDS_CHILD_ROLES({{"monitor", &monitor_role}, {"battery", &battery_role}});

// ---- helpers -------------------------------------------------------------------------------------

using slamadapt::test::lines_of;
using slamadapt::test::slurp;
using slamadapt::test::wait_exit_within;
using slamadapt::test::wait_until;

std::vector<nlohmann::json> events_of(const fs::path& out) {
  std::vector<nlohmann::json> events;
  for (const auto& line : lines_of(out / "events.jsonl")) {
    if (nlohmann::json::accept(line)) {
      events.push_back(nlohmann::json::parse(line));
    } else {
      ADD_FAILURE() << "events.jsonl line is not JSON: " << line;
    }
  }
  return events;
}

std::vector<nlohmann::json> of_kind(const std::vector<nlohmann::json>& events, const std::string& kind) {
  std::vector<nlohmann::json> out;
  for (const auto& e : events) {
    if (e.at("kind") == kind) out.push_back(e);
  }
  return out;
}

/// Nothing lost: a frames.csv row for every frame in, rows of the header's width, a trajectory
/// line (8 finite numbers) for every good pose, `stopped` the last event. Returns the summary.
nlohmann::json expect_no_output_lost(const fs::path& out) {
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  const auto rows = lines_of(out / "frames.csv");
  const auto in = summary.at("frames").at("in").get<std::size_t>();
  EXPECT_EQ(rows.size(), in + 1) << "a frames.csv row per frame in";
  EXPECT_EQ(summary.at("rows_written").get<std::size_t>(), in);
  const auto columns = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(columns(rows[i]), columns(rows[0])) << i;
  std::size_t poses = 0;
  for (const auto& line : lines_of(out / "trajectory.txt")) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    int n = 0;
    for (double v; fields >> v;) n += std::isfinite(v) ? 1 : 100;
    EXPECT_EQ(n, 8) << "trajectory.txt: '" << line << "'";
    ++poses;
  }
  EXPECT_GT(poses, 0u);
  const auto events = events_of(out);
  EXPECT_FALSE(events.empty());
  if (!events.empty()) {
    EXPECT_EQ(events.back().at("kind"), "stopped");
  }
  return summary;
}

// ---- a SLAM plugin that misbehaves ---------------------------------------------------------------

struct PluginFault {
  const char* fault;
  const char* says;  ///< in the slam_fault event's reason
};

class FaultyPlugin : public ::testing::TestWithParam<PluginFault> {};

TEST_P(FaultyPlugin, IsReportedRestartedAndLosesNoOutput) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  // 60 frames, a fault on frames 19, 39 and 59; a stall lasts 0.6 s against a 0.2 s watchdog.
  const pid_t pid = slamadapt::test::spawn_program(
      kProgram,
      {"run", "--source", "synthetic:handheld?frames=60&width=64", "--pipeline", kPlugin,
       "--profiles", "none", "--gate", "every", "--set", std::string("fault=") + GetParam().fault,
       "--set", "fault_every=20", "--set", "stall_ms=600", "--watchdog", "0.2", "--battery",
       "fixed:1", "--quiet", "--no-plot", "--out", out.string()},
      dir);
  ASSERT_EQ(wait_exit_within(pid, 60s), 0) << slurp(dir / "stderr.txt");
  const auto summary = expect_no_output_lost(out);
  EXPECT_EQ(summary.at("frames").at("in"), 60);
  EXPECT_EQ(summary.at("stop_reason"), "source_ended") << summary.dump();
  EXPECT_EQ(summary.at("pipeline_restarts"), 3) << summary.dump();
  const auto events = events_of(out);
  const auto faults = of_kind(events, "slam_fault");
  ASSERT_GE(faults.size(), 3u) << slurp(out / "events.jsonl");
  EXPECT_NE(faults.front().at("reason").get<std::string>().find(GetParam().says), std::string::npos)
      << faults.front().dump();
  EXPECT_EQ(of_kind(events, "pipeline_restarted").size(), 3u) << slurp(out / "events.jsonl");
  // The frames after each fault are tracked again: the trajectory has every frame but the three.
  std::size_t poses = 0;
  for (const auto& line : lines_of(out / "trajectory.txt")) poses += !line.empty() && line[0] != '#';
  EXPECT_EQ(poses, 57u);
}

INSTANTIATE_TEST_SUITE_P(
    RuntimeFaultsCli, FaultyPlugin,
    ::testing::Values(PluginFault{"throw", "fault plugin: thrown at frame 19"},
                      PluginFault{"fail", "fault plugin: failed at frame 19"},
                      PluginFault{"stall", "still running after"}, PluginFault{"nan", "not finite"}),
    [](const ::testing::TestParamInfo<PluginFault>& p) { return std::string(p.param.fault); });

// ---- DDS peers and battery sources that go away -------------------------------------------------

/// `slamadapt run` in real time on a long stream with DDS on (loopback, domain 171, namespace
/// "faults"), the fault plugin as SLAM; ended by the test with SIGINT.
pid_t spawn_dds_run(const fs::path& dir, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {
      "run", "--source", "synthetic:handheld?frames=100000&width=64", "--realtime", "--pipeline",
      kPlugin, "--profiles", "none", "--gate", "every", "--dds-domain", std::to_string(kDomain),
      "--dds-ns", "faults", "--dds-config", slamadapt::test::dds_loopback_file(), "--quiet",
      "--no-plot", "--out", (dir / "out").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return slamadapt::test::spawn_program(kProgram, args, dir);
}

std::size_t rows_of(const fs::path& out) { return lines_of(out / "frames.csv").size(); }

TEST(RuntimeFaultsCli, DdsPeersThatComeAndGoAreReportedAndLoseNoOutput) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  const pid_t pid = spawn_dds_run(dir, {"--battery", "fixed:1"});
  ASSERT_TRUE(wait_until([&] { return rows_of(out) > 10; }, 30s)) << slurp(dir / "stderr.txt");
  const std::map<std::string, std::string> env = {{"DDS_DOMAIN", std::to_string(kDomain)},
                                                  {"DDS_STATES", "5"}};
  // Two subscribers that come, hear the run and leave; a third killed without a goodbye.
  for (int i = 0; i < 2; ++i) {
    ChildProcess peer("monitor", env);
    EXPECT_NE(peer.next_line(20s).find("state"), std::string::npos) << "peer " << i;
    EXPECT_EQ(peer.wait(30s), 0) << "peer " << i;
    std::this_thread::sleep_for(500ms);
  }
  {
    ChildProcess peer("monitor", {{"DDS_DOMAIN", std::to_string(kDomain)}, {"DDS_STATES", "1000000"}});
    EXPECT_NE(peer.next_line(20s).find("state"), std::string::npos);
    // Killed once the run has reported it (the run looks every 200 ms), so the run's report of it
    // does not depend on how fast this machine is.
    const auto third_seen = [&] {
      return slurp(out / "events.jsonl").find("matched so far: 3") != std::string::npos;
    };
    EXPECT_TRUE(wait_until(third_seen, 20s)) << slurp(out / "events.jsonl");
    peer.kill_now();
  }
  const std::size_t rows_before_end = rows_of(out);
  EXPECT_TRUE(wait_until([&] { return rows_of(out) > rows_before_end; }, 60s))
      << "the run goes on after the peers";
  kill(pid, SIGINT);
  ASSERT_EQ(wait_exit_within(pid, 30s), 0) << slurp(dir / "stderr.txt");
  expect_no_output_lost(out);
  const auto peers = of_kind(events_of(out), "dds_peers");
  int came = 0, went = 0;
  for (const auto& e : peers) {
    const std::string why = e.at("reason");
    came += why.find("state 0 -> 1") != std::string::npos;
    went += why.find("state 1 -> 0") != std::string::npos;
  }
  EXPECT_GE(came, 3) << slurp(out / "events.jsonl");
  EXPECT_GE(went, 2) << slurp(out / "events.jsonl");  // the killed one goes at its lease's end
}

TEST(RuntimeFaultsCli, DdsBatteryPublisherThatGoesAwayFallsBackAndTheRunGoesOn) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  const pid_t pid = spawn_dds_run(dir, {"--battery", "dds"});
  ASSERT_TRUE(wait_until([&] { return rows_of(out) > 10; }, 30s)) << slurp(dir / "stderr.txt");
  {
    ChildProcess publisher("battery", {{"DDS_DOMAIN", std::to_string(kDomain)}});
    EXPECT_NE(publisher.next_line(30s).find("sent"), std::string::npos);
    std::this_thread::sleep_for(1500ms);
    publisher.kill_now();  // gone without a goodbye, as a crashed battery node
  }
  // The last sample goes stale after the reader's 10 s: a battery_fallback naming it.
  const auto stale = [&] { return slurp(out / "events.jsonl").find("stale") != std::string::npos; };
  ASSERT_TRUE(wait_until(stale, 30s)) << slurp(out / "events.jsonl");
  const std::size_t rows_at_fallback = rows_of(out);
  EXPECT_TRUE(wait_until([&] { return rows_of(out) > rows_at_fallback; }, 60s))
      << "the run goes on on the fallback level";
  kill(pid, SIGINT);
  ASSERT_EQ(wait_exit_within(pid, 30s), 0) << slurp(dir / "stderr.txt");
  expect_no_output_lost(out);
  const auto fallbacks = of_kind(events_of(out), "battery_fallback");
  ASSERT_GE(fallbacks.size(), 2u) << slurp(out / "events.jsonl");  // none yet; back; stale
  EXPECT_NE(fallbacks.back().at("reason").get<std::string>().find("stale"), std::string::npos)
      << fallbacks.back().dump();
}

TEST(RuntimeFaultsCli, SysfsBatteryFolderDeletedMidRunFallsBackAndTheRunGoesOn) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  const fs::path battery = dir / "BAT0";
  fs::create_directories(battery);
  std::ofstream(battery / "capacity") << "80\n";
  const pid_t pid = slamadapt::test::spawn_program(
      kProgram,
      {"run", "--source", "synthetic:handheld?frames=100000&width=64", "--realtime", "--pipeline",
       kPlugin, "--profiles", "none", "--gate", "every", "--battery", "sysfs:" + battery.string(),
       "--quiet", "--no-plot", "--out", (dir / "out").string()},
      dir);
  ASSERT_TRUE(wait_until([&] { return rows_of(out) > 30; }, 30s)) << slurp(dir / "stderr.txt");
  fs::remove_all(battery);
  const auto fell_back = [&] {
    return slurp(out / "events.jsonl").find("battery_fallback") != std::string::npos;
  };
  ASSERT_TRUE(wait_until(fell_back, 20s)) << slurp(out / "events.jsonl");
  const std::size_t rows_at_fallback = rows_of(out);
  EXPECT_TRUE(wait_until([&] { return rows_of(out) > rows_at_fallback; }, 60s)) << "the run goes on";
  kill(pid, SIGINT);
  ASSERT_EQ(wait_exit_within(pid, 30s), 0) << slurp(dir / "stderr.txt");
  expect_no_output_lost(out);
  const auto fallbacks = of_kind(events_of(out), "battery_fallback");
  ASSERT_EQ(fallbacks.size(), 1u) << slurp(out / "events.jsonl");
  EXPECT_NE(fallbacks.front().at("reason").get<std::string>().find("battery reading failed"),
            std::string::npos) << fallbacks.front().dump();
}

}  // namespace
