// Commands over DDS between two processes on loopback (domains 151, 152, 165): they are opt-in,
// every command of a 3,000-command burst is answered (accepted, rate limited, or dropped: queue
// full), the origin of an answer is the DDS publication it came from, not what the sample claims,
// and a command with a 1 MB field or bytes that are not UTF-8 is refused with an answer of
// bounded size that every JSON writer can write.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "dds_test_util.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "slamadapt/runtime/report/json_forms.hpp"

namespace {

using namespace slamadapt::runtime;
using slamadapt::test::ChildProcess;
using slamadapt::test::env_int;
using slamadapt::test::loopback_options;
using json = nlohmann::json;
using namespace std::chrono_literals;

/// An operator's side on the child's domain: a commander and an events monitor, connected (the
/// bridge found and the events reader matched) or false after printing why.
struct Operator {
  DdsOptions o = loopback_options(env_int("DDS_DOMAIN", 0), "cmd_test");
  DdsMonitor monitor{[this] {
    DdsMonitorOptions mo;
    mo.dds = o;
    mo.state = false;
    return mo;
  }()};
  DdsCommander commander{o};

  bool connect() {
    if (!commander.wait_for_bridge(10s)) {
      std::printf("{\"error\": \"no bridge\"}\n");
      return false;
    }
    const auto t0 = std::chrono::steady_clock::now();
    while (monitor.events_reader_status().matched == 0 &&
           std::chrono::steady_clock::now() - t0 < 10s) {
      std::this_thread::sleep_for(10ms);
    }
    return true;
  }
};

/// Sends DDS_COUNT pause commands (ids 1..N, claiming to be groundstation-1) in one burst and
/// prints how each was answered.
int burst_role() {
  Operator op;
  if (!op.connect()) return 1;
  DdsMonitor& monitor = op.monitor;
  DdsCommander& commander = op.commander;
  const auto count = static_cast<std::uint64_t>(env_int("DDS_COUNT", 10));
  std::map<std::uint64_t, int> answers_per_id;
  std::map<std::string, int> reasons;  // by their first two words
  std::set<std::string> origins;
  int accepted = 0;
  monitor.on_event([&](const AdaptationEvent& e) {
    if (e.kind != EventKind::kCommandAccepted && e.kind != EventKind::kCommandRejected) return;
    ++answers_per_id[e.command_id];
    origins.insert(e.command_origin);
    if (e.kind == EventKind::kCommandAccepted) {
      ++accepted;
    } else {
      const auto second_space = e.reason.find(' ', e.reason.find(' ') + 1);
      ++reasons[e.reason.substr(0, second_space)];
    }
  });
  for (std::uint64_t id = 1; id <= count; ++id) {
    Command c;
    c.kind = CommandKind::kPauseGating;
    c.id = id;
    c.origin = "groundstation-1";
    commander.send(c);
  }
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (answers_per_id.size() < count && std::chrono::steady_clock::now() < deadline) {
    monitor.poll(50ms);
  }
  monitor.poll(300ms);  // a second answer to any id would show now
  int answered_twice = 0;
  for (const auto& [id, n] : answers_per_id) answered_twice += n > 1 ? 1 : 0;
  std::printf("%s\n", json{{"answered", answers_per_id.size()},
                           {"answered_twice", answered_twice},
                           {"accepted", accepted},
                           {"reasons", reasons},
                           {"origins", origins}}
                          .dump()
                          .c_str());
  return 0;
}

/// Sends force_profile with a 1 MB profile name (id 1), one with a 1 MB origin (id 2) and one whose
/// profile name is not UTF-8 (id 3); prints, per answer, its kind, reason, and the sizes of the
/// answer's fields and of its events.jsonl line.
int oversized_role() {
  Operator op;
  if (!op.connect()) return 1;
  DdsMonitor& monitor = op.monitor;
  DdsCommander& commander = op.commander;
  json answers = json::object();
  monitor.on_event([&](const AdaptationEvent& e) {
    if (e.kind != EventKind::kCommandAccepted && e.kind != EventKind::kCommandRejected) return;
    const std::string line = event_json(e);  // throws on bytes that are not UTF-8 unless replaced
    answers[std::to_string(e.command_id)] = {
        {"accepted", e.kind == EventKind::kCommandAccepted},
        {"reason", e.reason.substr(0, 120)},
        {"field_bytes", e.reason.size() + e.to_profile.size() + e.command_origin.size()},
        {"line_bytes", line.size()},
        {"replaced", line.find("\xEF\xBF\xBD") != std::string::npos}};
  });
  const std::string mega(1 << 20, 'p');
  Command c;
  c.kind = CommandKind::kForceProfile;
  c.id = 1;
  c.profile = mega;
  commander.send(c);
  c.id = 2;
  c.profile = "light";
  c.origin = mega;
  commander.send(c);
  c.id = 3;
  c.profile = "li\xff\xfeght";
  c.origin = "";
  commander.send(c);
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (answers.size() < 3 && std::chrono::steady_clock::now() < deadline) monitor.poll(50ms);
  std::printf("%s\n", answers.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"burst", &burst_role}, {"oversized", &oversized_role}});

json run_burst(int domain, int count) {
  ChildProcess child("burst", {{"DDS_DOMAIN", std::to_string(domain)},
                               {"DDS_COUNT", std::to_string(count)}});
  const std::string line = child.next_line(90s);
  EXPECT_EQ(child.wait(10s), 0);
  return json::parse(line.empty() ? "{}" : line, nullptr, false);
}

void expect_origin_is_the_publication(const json& r) {
  ASSERT_TRUE(r.contains("origins")) << r.dump();
  ASSERT_EQ(r["origins"].size(), 1u) << "one sender, one origin: " << r.dump();
  const std::string origin = r["origins"][0];
  // dds:<16-byte participant GUID in 4 hex groups> (claims '...')
  EXPECT_EQ(origin.rfind("dds:", 0), 0u) << origin;
  EXPECT_EQ(origin.find("dds:unknown"), std::string::npos) << origin;
  EXPECT_EQ(std::count(origin.begin(), origin.end(), '.'), 3) << origin;
  EXPECT_NE(origin.find("(claims 'groundstation-1')"), std::string::npos) << origin;
  EXPECT_NE(origin.rfind("groundstation-1", 0), 0u) << "the claim must not be taken as the origin";
}

TEST(DdsCommands, AreOptInAndRefusedWithAnAnswerByDefault) {
  DdsBridgeOptions bo;  // accept_commands left at its default
  bo.dds = loopback_options(151, "cmd_test");
  bo.battery = BatteryInput::kNone;
  DdsBridge bridge(bo);
  const json r = run_burst(151, 10);
  ASSERT_TRUE(r.contains("answered")) << r.dump();
  EXPECT_EQ(r["answered"], 10);
  EXPECT_EQ(r["accepted"], 0);
  EXPECT_EQ(r["reasons"].value("commands are", 0), 10) << r.dump();
  Command c;
  EXPECT_FALSE(bridge.pop_command(c));
  expect_origin_is_the_publication(r);
}

TEST(DdsCommands, EveryCommandOfA3000BurstIsAnsweredOnce) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(152, "cmd_test");
  bo.battery = BatteryInput::kNone;
  bo.accept_commands = true;
  DdsBridge bridge(bo);
  const json r = run_burst(152, 3000);
  std::printf("burst answers: %s\n", r.dump().c_str());  // the figures docs/dds.md quotes
  ASSERT_TRUE(r.contains("answered")) << r.dump();
  EXPECT_EQ(r["answered"], 3000) << r.dump();
  EXPECT_EQ(r["answered_twice"], 0) << r.dump();
  // The burst allowance is taken at once, plus what the bucket refills (10/s) while the burst is
  // handled, up to what the bridge's queue holds (nobody pops it here); the rest is rate limited
  // or dropped with a "queue full" answer.
  const int accepted = r["accepted"].get<int>();
  EXPECT_GE(accepted, bo.command_burst) << r.dump();
  EXPECT_LE(accepted, int(bo.command_queue_capacity)) << r.dump();
  int rejected = 0;
  for (const auto& [reason, n] : r["reasons"].items()) {
    EXPECT_TRUE(reason == "rate limited:" || reason == "dropped: queue") << reason;
    rejected += n.get<int>();
  }
  EXPECT_EQ(r["accepted"].get<int>() + rejected, 3000);
  const DdsBridgeStats s = bridge.stats();
  EXPECT_EQ(s.commands_received, 3000u);
  EXPECT_EQ(s.commands_accepted + s.commands_rejected, 3000u);
  EXPECT_GE(s.commands_rate_limited, 1u);
  EXPECT_EQ(s.events_dropped, 0u);
  int queued = 0;
  Command c;
  while (bridge.pop_command(c)) ++queued;
  EXPECT_EQ(queued, accepted);
  expect_origin_is_the_publication(r);
}

TEST(DdsCommands, AFieldOverItsBoundOrNotUtf8IsRefusedWithABoundedAnswer) {
  DdsBridgeOptions bo;
  bo.dds = loopback_options(165, "cmd_test");
  bo.battery = BatteryInput::kNone;
  bo.accept_commands = true;
  bo.profile_names = {"light", "robust"};
  DdsBridge bridge(bo);
  ChildProcess child("oversized", {{"DDS_DOMAIN", "165"}});
  const std::string line = child.next_line(90s);
  EXPECT_EQ(child.wait(10s), 0);
  const json r = json::parse(line.empty() ? "{}" : line, nullptr, false);
  ASSERT_TRUE(r.is_object() && r.size() == 3) << line.substr(0, 2000);
  for (const char* id : {"1", "2"}) {
    EXPECT_FALSE(r[id]["accepted"].get<bool>()) << r.dump();
    EXPECT_NE(r[id]["reason"].get<std::string>().find("is longer than 256 bytes"),
              std::string::npos)
        << r.dump();
  }
  EXPECT_NE(r["1"]["reason"].get<std::string>().find("field 'profile'"), std::string::npos);
  EXPECT_NE(r["2"]["reason"].get<std::string>().find("field 'origin'"), std::string::npos);
  EXPECT_FALSE(r["3"]["accepted"].get<bool>()) << "no profile of that name: " << r.dump();
  EXPECT_TRUE(r["3"]["replaced"].get<bool>()) << "bytes that are not UTF-8 written as U+FFFD";
  for (const auto& [id, answer] : r.items()) {
    EXPECT_LT(answer["field_bytes"].get<int>(), 2000) << id << ": " << r.dump();
    EXPECT_LT(answer["line_bytes"].get<int>(), 2000) << id << ": " << r.dump();
  }
  Command c;
  EXPECT_FALSE(bridge.pop_command(c)) << "no refused command reaches the runtime";
}

}  // namespace
