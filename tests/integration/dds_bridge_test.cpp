// The DDS bridge with real participants in two processes on loopback (domains 40..49): a late
// joiner gets the current state at once, events arrive in order and complete under a burst, a
// subscriber that comes and goes (or is killed) does not disturb the publisher, bad commands are
// rejected with a reason and change nothing, battery samples arrive as values the gate uses.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "dds_test_util.hpp"
#include "slamadapt/policies/frame_gate.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "test_data.hpp"

namespace {

using namespace slamadapt::runtime;
using slamadapt::test::ChildProcess;
using slamadapt::test::env_int;
using slamadapt::test::env_or;
using slamadapt::test::loopback_options;
using json = nlohmann::json;
using namespace std::chrono_literals;

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void emit(const json& j) {
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

// ---- child roles (run in the second process) --------------------------------------------------

/// Subscribes to the state and prints the first sample it gets, with how long that took.
int state_reader_role() {
  DdsMonitorOptions mo;
  mo.dds = loopback_options(env_int("DDS_DOMAIN", 0));
  mo.events = false;
  const auto t0 = std::chrono::steady_clock::now();
  DdsMonitor monitor(mo);
  bool got = false;
  RuntimeState first;
  monitor.on_state([&](const RuntimeState& s) {
    if (!got) first = s;
    got = true;
  });
  const auto deadline = t0 + std::chrono::milliseconds(env_int("DDS_TIMEOUT_MS", 5000));
  while (!got && std::chrono::steady_clock::now() < deadline) monitor.poll(50ms);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const DdsReaderStatus st = monitor.state_reader_status();
  emit({{"got", got},
        {"ms", ms},
        {"profile", first.active_profile.str()},
        {"frames_in", first.counters.frames_in},
        {"matched", st.matched},
        {"incompatible_qos", st.incompatible_qos}});
  return 0;
}

/// Prints "ready" once matched, then the sequence numbers of all events until DDS_COUNT arrived
/// or the time is up (or, with DDS_HOLD_MS, for that long).
int event_reader_role() {
  DdsMonitorOptions mo;
  mo.dds = loopback_options(env_int("DDS_DOMAIN", 0));
  mo.state = false;
  DdsMonitor monitor(mo);
  std::vector<std::uint64_t> seq;
  std::vector<std::string> reasons;
  monitor.on_event([&](const AdaptationEvent& e) {
    seq.push_back(e.sequence);
    reasons.push_back(e.reason);
  });
  const auto t0 = std::chrono::steady_clock::now();
  while (monitor.events_reader_status().matched == 0 && std::chrono::steady_clock::now() - t0 < 5s) {
    std::this_thread::sleep_for(10ms);
  }
  emit({{"ready", monitor.events_reader_status().matched > 0}});
  const auto count = static_cast<std::size_t>(env_int("DDS_COUNT", 0));
  const int hold_ms = env_int("DDS_HOLD_MS", 0);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(hold_ms > 0 ? hold_ms : env_int("DDS_TIMEOUT_MS", 8000));
  while (std::chrono::steady_clock::now() < deadline && (hold_ms > 0 || seq.size() < count)) {
    monitor.poll(20ms);
  }
  emit({{"sequence", seq}, {"reasons", reasons}});
  return 0;
}

/// Sends the commands of the "bad command" test and prints the answers it gets.
int commander_role() {
  const DdsOptions o = loopback_options(env_int("DDS_DOMAIN", 0));
  DdsMonitorOptions mo;
  mo.dds = o;
  mo.state = false;
  DdsMonitor monitor(mo);
  DdsCommander commander(o);
  if (!commander.wait_for_bridge(5s)) {
    emit({{"error", "no bridge"}});
    return 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (monitor.events_reader_status().matched == 0 && std::chrono::steady_clock::now() - t0 < 5s) {
    std::this_thread::sleep_for(10ms);
  }
  Command c;
  c.origin = "test";
  c.id = 1;
  c.kind = CommandKind::kReleaseProfile;
  commander.send(c, "explode");  // unknown kind
  c.id = 2;
  c.kind = CommandKind::kSetAteTarget;
  c.ate_target_m = -0.5;
  commander.send(c);
  c.id = 3;
  c.ate_target_m = std::nan("");
  commander.send(c);
  c.id = 4;
  c.kind = CommandKind::kForceProfile;
  c.profile = "no_such_profile";
  commander.send(c);
  c.id = 5;
  c.profile.clear();
  commander.send(c);
  c.id = 6;
  c.profile = "robust";
  commander.send(c);  // the one valid command
  const std::size_t expected = static_cast<std::size_t>(env_int("DDS_COUNT", 6));
  json answers = json::array();
  monitor.on_event([&](const AdaptationEvent& e) {
    answers.push_back(
        {{"id", e.command_id}, {"kind", std::string(to_string(e.kind))}, {"reason", e.reason}});
  });
  const auto deadline = std::chrono::steady_clock::now() + 8s;
  while (answers.size() < expected && std::chrono::steady_clock::now() < deadline) {
    monitor.poll(20ms);
  }
  emit({{"answers", answers}});
  return 0;
}

/// Publishes battery samples: DDS_LAYOUT ros2|px4, DDS_VALUES comma-separated ("nan" allowed).
int battery_role() {
  const DdsOptions o = loopback_options(env_int("DDS_DOMAIN", 0));
  const BatteryInput layout = env_or("DDS_LAYOUT", "ros2") == "px4" ? BatteryInput::kPx4BatteryStatus
                                                                    : BatteryInput::kRos2BatteryState;
  DdsBatteryPublisher pub(o, layout);
  if (!pub.wait_for_reader(60s)) {
    emit({{"error", "no reader"}});
    return 1;
  }
  std::string values = env_or("DDS_VALUES", "");
  const std::string step_file = env_or("DDS_STEP_FILE", "");
  int step = 0;
  std::size_t pos = 0;
  while (pos <= values.size()) {
    const auto comma = values.find(',', pos);
    const std::string v = values.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    BatterySample s;
    s.stamp_s = 100.0;
    s.voltage_v = 15.2;
    if (v == "absent") {
      s.present = false;
      pub.publish(s);
    } else {
      pub.publish(s, std::stof(v));  // on the wire as given (nan, 0.37, 57)
    }
    emit({{"sent", v}});
    ++step;
    // The bridge keeps only the latest sample: with DDS_STEP_FILE, wait until the test has seen
    // this one (it writes the step number into the file), sending it again every 100 ms (the topic
    // is best-effort, and the reader may not have matched this writer yet: the writer seeing the
    // reader says nothing of that); else give it 100 ms.
    if (step_file.empty()) {
      std::this_thread::sleep_for(100ms);
    } else {
      const auto until = std::chrono::steady_clock::now() + 120s;
      auto resend = std::chrono::steady_clock::now() + 100ms;
      while (std::chrono::steady_clock::now() < until) {
        std::ifstream in(step_file);
        int seen = 0;
        if (in >> seen && seen >= step) break;
        if (std::chrono::steady_clock::now() >= resend) {
          if (v == "absent") {
            pub.publish(s);
          } else {
            pub.publish(s, std::stof(v));
          }
          resend += 100ms;
        }
        std::this_thread::sleep_for(5ms);
      }
    }
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  std::this_thread::sleep_for(env_int("DDS_HOLD_MS", 300) * 1ms);
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"state_reader", &state_reader_role},
                           {"event_reader", &event_reader_role},
                           {"commander", &commander_role},
                           {"battery", &battery_role}});

// ---- tests -------------------------------------------------------------------------------------

json next_json(ChildProcess& child, std::chrono::milliseconds timeout) {
  const std::string line = child.next_line(timeout);
  if (line.empty()) return json::object();
  return json::parse(line, nullptr, false);
}

RuntimeState make_state(const char* profile, std::uint64_t frames_in) {
  RuntimeState s;
  s.wall_ns = wall_now_ns();
  s.active_profile = profile;
  s.tau_I = 0.05;
  s.tau_D = 0.04;
  s.battery_soc = 0.8;
  s.counters.frames_in = frames_in;
  s.running = true;
  return s;
}

bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(DdsBridge, LateJoinerGetsCurrentStateAtOnce) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(40);
  bo.battery = BatteryInput::kNone;
  DdsBridge bridge(bo);
  bridge.post_state(make_state("fast", 10));
  bridge.post_state(make_state("balanced", 41));
  bridge.post_state(make_state("robust", 42));  // the current state
  ASSERT_TRUE(wait_until([&] { return bridge.stats().states_published >= 1; }, 2s));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(bridge.state_writer_status().matched, 0u) << "no reader yet: the joiner is late";

  ChildProcess child("state_reader", {{"DDS_DOMAIN", "40"}});
  const json r = next_json(child, 10s);
  ASSERT_TRUE(r.value("got", false)) << r.dump();
  EXPECT_EQ(r["profile"], "robust");
  EXPECT_EQ(r["frames_in"], 42);
  EXPECT_LT(r["ms"].get<double>(), 3000.0) << "late joiner waited too long for the state";
  EXPECT_EQ(r["incompatible_qos"], 0);
  EXPECT_EQ(child.wait(5s), 0);
  const DdsWriterStatus w = bridge.state_writer_status();
  EXPECT_GE(w.matched_total, 1u);
  EXPECT_EQ(w.incompatible_qos, 0u);
}

TEST(DdsBridge, EventsArriveInOrderAndNoneIsLostUnderABurst) {
  constexpr int kBurst = 2000;
  DdsBridgeOptions bo;
  bo.dds = loopback_options(41);
  bo.battery = BatteryInput::kNone;
  bo.events_depth = 100;
  bo.event_queue_capacity = 4096;
  DdsBridge bridge(bo);
  ChildProcess child("event_reader", {{"DDS_DOMAIN", "41"}, {"DDS_COUNT", std::to_string(kBurst)}});
  ASSERT_TRUE(next_json(child, 10s).value("ready", false));
  ASSERT_TRUE(wait_until([&] { return bridge.events_writer_status().matched >= 1; }, 5s));
  for (int i = 0; i < kBurst; ++i) {  // as fast as the caller can post
    AdaptationEvent e;
    e.kind = EventKind::kProfileSwitch;
    e.wall_ns = wall_now_ns();
    e.reason = "burst " + std::to_string(i);
    bridge.post_event(e);
  }
  const json r = next_json(child, 15s);
  ASSERT_TRUE(r.contains("sequence")) << r.dump();
  const auto seq = r["sequence"].get<std::vector<std::uint64_t>>();
  const auto reasons = r["reasons"].get<std::vector<std::string>>();
  ASSERT_EQ(seq.size(), std::size_t(kBurst)) << "events lost";
  for (int i = 0; i < kBurst; ++i) {
    ASSERT_EQ(seq[i], std::uint64_t(i)) << "out of order or gap at " << i;
    ASSERT_EQ(reasons[i], "burst " + std::to_string(i));
  }
  EXPECT_EQ(bridge.stats().events_dropped, 0u);
  EXPECT_EQ(bridge.stats().write_failures, 0u);
  EXPECT_EQ(bridge.events_writer_status().incompatible_qos, 0u);
}

TEST(DdsBridge, SubscriberThatComesAndGoesDoesNotDisturbThePublisher) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(42);
  bo.battery = BatteryInput::kNone;
  DdsBridge bridge(bo);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> posted_events{0};
  std::vector<double> post_us;
  post_us.reserve(20000);
  std::thread producer([&] {  // a runtime posting at ~500 Hz
    std::uint64_t n = 0;
    while (!stop.load()) {
      const auto t0 = std::chrono::steady_clock::now();
      bridge.post_state(make_state("fast", n));
      FrameDecision d;
      d.index = std::int64_t(n);
      d.sequence = n;
      bridge.post_decision(d);
      post_us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      if (n % 50 == 0) {
        AdaptationEvent e;
        e.kind = EventKind::kProfileSwitch;
        e.reason = "tick " + std::to_string(n);
        bridge.post_event(e);
        ++posted_events;
      }
      ++n;
      std::this_thread::sleep_for(2ms);
    }
  });
  for (int round = 0; round < 3; ++round) {  // joins, reads, leaves (cleanly, then killed)
    ChildProcess child("event_reader", {{"DDS_DOMAIN", "42"}, {"DDS_HOLD_MS", "400"}});
    ASSERT_TRUE(next_json(child, 10s).value("ready", false));
    if (round == 2) {
      std::this_thread::sleep_for(200ms);
      child.kill_now();  // no goodbye: the writer must not wait for a dead reader
    } else {
      const json r = next_json(child, 10s);
      EXPECT_FALSE(r["sequence"].empty()) << "round " << round;
      EXPECT_EQ(child.wait(5s), 0);
    }
  }
  std::this_thread::sleep_for(300ms);
  stop = true;
  producer.join();
  ASSERT_TRUE(wait_until([&] { return bridge.stats().events_published == posted_events.load(); }, 3s));
  const DdsBridgeStats s = bridge.stats();
  EXPECT_EQ(s.events_dropped, 0u);
  EXPECT_EQ(s.write_failures, 0u);
  EXPECT_EQ(s.decisions_dropped, 0u);
  std::sort(post_us.begin(), post_us.end());
  ASSERT_FALSE(post_us.empty());
  const double p99 = post_us[post_us.size() * 99 / 100];
  // Posting never waits for DDS; the bound only leaves room for scheduling noise on a shared
  // 2-core machine (a post that waited for a reliable writer would take >= 100 ms).
  EXPECT_LT(p99, 5000.0) << "posting state+decision took p99 " << p99 << " us";
  // A subscriber that arrives after all that still gets the current state.
  ChildProcess late("state_reader", {{"DDS_DOMAIN", "42"}});
  const json r = next_json(late, 10s);
  EXPECT_TRUE(r.value("got", false)) << r.dump();
}

TEST(DdsBridge, MalformedOrOutOfRangeCommandsAreRejectedWithAReasonAndChangeNothing) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(43);
  bo.battery = BatteryInput::kNone;
  bo.profile_names = {"fast", "robust"};
  bo.accept_commands = true;
  DdsBridge bridge(bo);
  ChildProcess child("commander", {{"DDS_DOMAIN", "43"}});
  const json r = next_json(child, 15s);
  ASSERT_TRUE(r.contains("answers")) << r.dump();
  std::map<std::uint64_t, json> by_id;
  for (const auto& a : r["answers"]) by_id[a["id"].get<std::uint64_t>()] = a;
  ASSERT_EQ(by_id.size(), 6u) << r.dump();
  for (std::uint64_t id = 1; id <= 5; ++id) {
    EXPECT_EQ(by_id[id]["kind"], "command_rejected") << id;
    EXPECT_FALSE(by_id[id]["reason"].get<std::string>().empty()) << id;
  }
  EXPECT_NE(by_id[1]["reason"].get<std::string>().find("explode"), std::string::npos);
  EXPECT_NE(by_id[2]["reason"].get<std::string>().find("ate_target_m"), std::string::npos);
  EXPECT_NE(by_id[3]["reason"].get<std::string>().find("ate_target_m"), std::string::npos);
  EXPECT_NE(by_id[4]["reason"].get<std::string>().find("no_such_profile"), std::string::npos);
  EXPECT_NE(by_id[5]["reason"].get<std::string>().find("profile"), std::string::npos);
  EXPECT_EQ(by_id[6]["kind"], "command_accepted");
  // Only the valid command reaches the runtime: the rejected ones changed nothing.
  Command c;
  ASSERT_TRUE(bridge.pop_command(c));
  EXPECT_EQ(c.kind, CommandKind::kForceProfile);
  EXPECT_EQ(c.profile, "robust");
  EXPECT_EQ(c.id, 6u);
  EXPECT_FALSE(bridge.pop_command(c));
  const DdsBridgeStats s = bridge.stats();
  EXPECT_EQ(s.commands_received, 6u);
  EXPECT_EQ(s.commands_rejected, 5u);
  EXPECT_EQ(s.commands_accepted, 1u);
  EXPECT_EQ(child.wait(5s), 0);
}

TEST(DdsBridge, CommandsAreRefusedAltogetherWhenConfigured) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(44);
  bo.battery = BatteryInput::kNone;
  bo.profile_names = {"fast", "robust"};
  bo.accept_commands = false;
  DdsBridge bridge(bo);
  ChildProcess child("commander", {{"DDS_DOMAIN", "44"}});
  const json r = next_json(child, 15s);
  ASSERT_TRUE(r.contains("answers")) << r.dump();
  ASSERT_EQ(r["answers"].size(), 6u);
  for (const auto& a : r["answers"]) {
    EXPECT_EQ(a["kind"], "command_rejected");
    EXPECT_NE(a["reason"].get<std::string>().find("disabled by configuration"), std::string::npos);
  }
  Command c;
  EXPECT_FALSE(bridge.pop_command(c));
  EXPECT_EQ(bridge.stats().commands_rejected, 6u);
}

void expect_battery_moves_gate(int domain, const char* layout) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(domain);
  bo.battery = std::string(layout) == "px4" ? BatteryInput::kPx4BatteryStatus
                                            : BatteryInput::kRos2BatteryState;
  DdsBridge bridge(bo);
  // full, then low; the out-of-range 57 (a 0..100 percentage) must be refused, keeping 0.15.
  const std::string step_file = (slamadapt::test::scratch_dir("battery") / "step").string();
  const auto seen = [&](int step) { std::ofstream(step_file) << step; };
  ChildProcess child("battery", {{"DDS_DOMAIN", std::to_string(domain)},
                                 {"DDS_LAYOUT", layout},
                                 {"DDS_VALUES", "0.95,0.15,57"},
                                 {"DDS_STEP_FILE", step_file}});
  // Waits are upper bounds: under ThreadSanitizer on a loaded 2-core machine a sample can take
  // more than 3 s to match and arrive; the child sends each value until it is seen.
  slamadapt::policies::GateOptions gate_options;
  const slamadapt::policies::MsBound bound{1.0, 1.0};
  ASSERT_EQ(next_json(child, 60s).value("sent", ""), "0.95");
  ASSERT_TRUE(wait_until([&] { return bridge.latest_battery().has_value(); }, 60s));
  ASSERT_TRUE(wait_until([&] { return std::abs(bridge.latest_battery()->soc - 0.95) < 1e-6; }, 60s))
      << "soc " << bridge.latest_battery()->soc;
  const DdsBatteryReading full = *bridge.latest_battery();
  seen(1);
  const double tau_full =
      slamadapt::policies::compute_thresholds(gate_options, full.soc, 0.0, bound).thresholds.intensity;
  ASSERT_EQ(next_json(child, 60s).value("sent", ""), "0.15");
  ASSERT_TRUE(wait_until([&] { return std::abs(bridge.latest_battery()->soc - 0.15) < 1e-6; }, 60s));
  const double tau_low = slamadapt::policies::compute_thresholds(gate_options,
                                                                 bridge.latest_battery()->soc, 0.0,
                                                                 bound).thresholds.intensity;
  EXPECT_GT(tau_low, tau_full) << "a drained battery must raise the gate's threshold";
  seen(2);
  ASSERT_EQ(next_json(child, 60s).value("sent", ""), "57");
  ASSERT_TRUE(wait_until([&] { return bridge.stats().battery_invalid >= 1; }, 60s));
  EXPECT_NEAR(bridge.latest_battery()->soc, 0.15, 1e-6) << "an invalid sample changed the value";
  EXPECT_NE(bridge.stats().last_battery_problem.find("57"), std::string::npos);
  seen(3);
  EXPECT_EQ(child.wait(5s), 0);
}

TEST(DdsBattery, Ros2BatteryStateSampleMovesTheGateThreshold) { expect_battery_moves_gate(45, "ros2"); }

TEST(DdsBattery, Px4BatteryStatusSampleMovesTheGateThreshold) { expect_battery_moves_gate(46, "px4"); }

TEST(DdsBattery, UnknownPercentageIsReportedAsUnknownNotAsEmpty) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(47);
  DdsBridge bridge(bo);
  // The child sends each value until the test says it has seen it (DDS_STEP_FILE): the battery
  // topic is best-effort, and a sample written before the reader matched the writer is lost.
  const std::string step_file = (slamadapt::test::scratch_dir("battery") / "step").string();
  ChildProcess child("battery", {{"DDS_DOMAIN", "47"}, {"DDS_VALUES", "0.5,nan"},
                                 {"DDS_STEP_FILE", step_file}});
  ASSERT_EQ(next_json(child, 60s).value("sent", ""), "0.5");
  ASSERT_TRUE(wait_until(
      [&] {
        const auto b = bridge.latest_battery();
        return b.has_value() && b->known() && std::abs(b->soc - 0.5) < 1e-6;
      },
      60s));
  std::ofstream(step_file) << 1;
  ASSERT_EQ(next_json(child, 60s).value("sent", ""), "nan");
  ASSERT_TRUE(wait_until(
      [&] {
        const auto b = bridge.latest_battery();
        return b.has_value() && !b->known();
      },
      60s))
      << "NaN percentage means unknown";
  std::ofstream(step_file) << 2;
  EXPECT_EQ(bridge.stats().battery_invalid, 0u);
  EXPECT_EQ(child.wait(5s), 0);
}

}  // namespace
