// DDS Security on loopback (domains 52..55, 157): with the governance made by
// scripts/make-dds-security.sh (no unauthenticated participants, read access control and
// encryption on every topic), a second process with valid credentials reads the bridge's state; one
// without credentials, or with an identity from an untrusted CA, gets nothing. The recipe's
// defaults (domains 0..230) work, and its permissions let only the controller write commands.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "dds_test_util.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "test_data.hpp"

namespace {

using namespace slamadapt::runtime;
using slamadapt::test::ChildProcess;
using json = nlohmann::json;
using namespace std::chrono_literals;

DdsSecurityOptions credentials(const std::filesystem::path& dir, const std::string& name) {
  DdsSecurityOptions s;
  const bool rogue = name == "rogue";  // brings its own CA for everything
  s.identity_ca = (dir / (rogue ? "rogue_ca.pem" : "identity_ca.pem")).string();
  s.identity_certificate = (dir / (name + ".pem")).string();
  s.private_key = (dir / (name + ".key")).string();
  s.permissions_ca = (dir / (rogue ? "rogue_ca.pem" : "permissions_ca.pem")).string();
  s.governance = (dir / (rogue ? "rogue_governance.p7s" : "governance.p7s")).string();
  s.permissions = (dir / (name + "_permissions.p7s")).string();
  return s;
}

/// Reads the state with credentials DDS_SEC_NAME from DDS_SEC_DIR (none when DDS_SEC_NAME is
/// empty) and prints whether a sample arrived within DDS_TIMEOUT_MS.
int secure_state_reader_role() {
  DdsMonitorOptions mo;
  mo.dds = slamadapt::test::loopback_options(slamadapt::test::env_int("DDS_DOMAIN", 0));
  mo.events = false;
  const std::string name = slamadapt::test::env_or("DDS_SEC_NAME", "");
  if (!name.empty()) mo.dds.security = credentials(slamadapt::test::env_or("DDS_SEC_DIR", ""), name);
  std::unique_ptr<DdsMonitor> created;
  try {
    created = std::make_unique<DdsMonitor>(mo);
  } catch (const std::exception& e) {
    std::printf("%s\n", json({{"got", false}, {"error", e.what()}}).dump().c_str());
    return 0;
  }
  DdsMonitor& monitor = *created;
  bool got = false;
  std::string profile;
  monitor.on_state([&](const RuntimeState& s) {
    got = true;
    profile = s.active_profile.str();
  });
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(slamadapt::test::env_int("DDS_TIMEOUT_MS", 8000));
  while (!got && std::chrono::steady_clock::now() < deadline) monitor.poll(50ms);
  std::printf("%s\n", json({{"got", got}, {"profile", profile}}).dump().c_str());
  return 0;
}

/// Tries to send a pause command (id 5) as DDS_SEC_NAME and prints whether the commands writer
/// could be created and how the command was answered.
int secure_commander_role() {
  DdsOptions o = slamadapt::test::loopback_options(slamadapt::test::env_int("DDS_DOMAIN", 0), "sec");
  o.security = credentials(slamadapt::test::env_or("DDS_SEC_DIR", ""),
                           slamadapt::test::env_or("DDS_SEC_NAME", ""));
  DdsMonitorOptions mo;
  mo.dds = o;
  mo.state = false;
  DdsMonitor monitor(mo);
  std::unique_ptr<DdsCommander> commander;
  try {
    commander = std::make_unique<DdsCommander>(o);
  } catch (const DdsError& e) {
    std::printf("%s\n", json({{"created", false}, {"error", e.what()}}).dump().c_str());
    return 0;
  }
  if (!commander->wait_for_bridge(10s)) {
    std::printf("%s\n", json({{"created", true}, {"error", "no bridge"}}).dump().c_str());
    return 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (monitor.events_reader_status().matched == 0 && std::chrono::steady_clock::now() - t0 < 10s) {
    std::this_thread::sleep_for(10ms);
  }
  std::string answer;
  std::string origin;
  monitor.on_event([&](const AdaptationEvent& e) {
    if (e.command_id == 5) {
      answer = std::string(to_string(e.kind));
      origin = e.command_origin;
    }
  });
  Command c;
  c.kind = CommandKind::kPauseGating;
  c.id = 5;
  commander->send(c);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (answer.empty() && std::chrono::steady_clock::now() < deadline) monitor.poll(50ms);
  std::printf("%s\n", json({{"created", true}, {"answer", answer}, {"origin", origin}}).dump().c_str());
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"secure_state_reader", &secure_state_reader_role},
                           {"secure_commander", &secure_commander_role}});

class DdsSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = slamadapt::test::scratch_dir("credentials");
    const std::string cmd = std::string(SLAMADAPT_SOURCE_DIR) + "/scripts/make-dds-security.sh '" +
                            dir_.string() + "' 40 79 runtime monitor > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }

  json read_state_as(int domain, const std::string& name, int timeout_ms) {
    ChildProcess child("secure_state_reader", {{"DDS_DOMAIN", std::to_string(domain)},
                                               {"DDS_SEC_DIR", dir_.string()},
                                               {"DDS_SEC_NAME", name},
                                               {"DDS_TIMEOUT_MS", std::to_string(timeout_ms)}});
    const std::string line = child.next_line(std::chrono::milliseconds(timeout_ms + 10000));
    EXPECT_EQ(child.wait(5s), 0);
    if (line.empty()) return json::object();
    return json::parse(line, nullptr, false);
  }

  std::unique_ptr<DdsBridge> secure_bridge(int domain) {
    DdsBridgeOptions bo;
    bo.dds = slamadapt::test::loopback_options(domain);
    bo.dds.security = credentials(dir_, "runtime");
    bo.battery = BatteryInput::kNone;
    auto bridge = std::make_unique<DdsBridge>(bo);
    RuntimeState s;
    s.active_profile = "secret_profile";
    bridge->post_state(s);
    return bridge;
  }

  std::filesystem::path dir_;
};

TEST_F(DdsSecurity, SecurityPluginsAreInstalled) {
  // The Debian package puts them next to libddsc in libddsc0debian/ (found by DdsOptions).
  bool found = false;
  for (const char* dir : {"/usr/lib/x86_64-linux-gnu/libddsc0debian", "/usr/lib/x86_64-linux-gnu",
                          "/usr/lib/aarch64-linux-gnu/libddsc0debian", "/usr/lib"}) {
    found = found || (std::filesystem::exists(std::string(dir) + "/libdds_security_auth.so") &&
                      std::filesystem::exists(std::string(dir) + "/libdds_security_ac.so") &&
                      std::filesystem::exists(std::string(dir) + "/libdds_security_crypto.so"));
  }
  EXPECT_TRUE(found) << "libdds_security_{auth,ac,crypto}.so not found";
}

TEST_F(DdsSecurity, ParticipantWithValidCredentialsReadsTheState) {
  const auto bridge = secure_bridge(52);
  const json r = read_state_as(52, "monitor", 8000);
  EXPECT_TRUE(r.value("got", false)) << r.dump();
  EXPECT_EQ(r.value("profile", ""), "secret_profile");
  EXPECT_FALSE(r.contains("error")) << r.dump();
}

TEST_F(DdsSecurity, ParticipantWithoutCredentialsCannotReadTheState) {
  const auto bridge = secure_bridge(53);
  const json r = read_state_as(53, "", 3000);
  ASSERT_TRUE(r.contains("got")) << r.dump();
  EXPECT_FALSE(r["got"].get<bool>()) << "an unauthenticated participant read the state";
  EXPECT_EQ(bridge->state_writer_status().matched, 0u);
}

TEST_F(DdsSecurity, ParticipantWithAnUntrustedIdentityCannotReadTheState) {
  const auto bridge = secure_bridge(54);
  const json r = read_state_as(54, "rogue", 3000);
  ASSERT_TRUE(r.contains("got")) << r.dump();
  EXPECT_FALSE(r["got"].get<bool>()) << "a participant with an untrusted identity read the state";
  EXPECT_FALSE(r.contains("error")) << "it must fail remotely, not at creation: " << r.dump();
  EXPECT_EQ(bridge->state_writer_status().matched, 0u);
}

}  // namespace

namespace {

TEST(DdsSecurityRecipe, DefaultsWorkAndOnlyTheControllerMayWriteCommands) {
  // As docs/dds-security.md says to run it: an output folder, nothing else (domains 0..230,
  // identities runtime, monitor, controller).
  const auto dir = slamadapt::test::scratch_dir("credentials");
  const std::string cmd = std::string(SLAMADAPT_SOURCE_DIR) + "/scripts/make-dds-security.sh '" +
                          dir.string() + "' > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  constexpr int kDomain = 157;
  DdsBridgeOptions bo;
  bo.dds = slamadapt::test::loopback_options(kDomain, "sec");
  bo.dds.security = credentials(dir, "runtime");
  bo.battery = BatteryInput::kNone;
  bo.accept_commands = true;
  DdsBridge bridge(bo);  // Cyclone refused the governance of 0..232 here ("Can not parse")

  const auto run_as = [&](const std::string& name) {
    ChildProcess child("secure_commander", {{"DDS_DOMAIN", std::to_string(kDomain)},
                                            {"DDS_SEC_DIR", dir.string()},
                                            {"DDS_SEC_NAME", name}});
    const std::string line = child.next_line(40s);
    EXPECT_EQ(child.wait(5s), 0);
    return json::parse(line.empty() ? "{}" : line, nullptr, false);
  };
  const json monitor = run_as("monitor");
  ASSERT_TRUE(monitor.contains("created")) << monitor.dump();
  EXPECT_FALSE(monitor["created"].get<bool>()) << "monitor may not write commands: " << monitor.dump();
  const json controller = run_as("controller");
  ASSERT_TRUE(controller.contains("created")) << controller.dump();
  EXPECT_TRUE(controller["created"].get<bool>()) << controller.dump();
  EXPECT_EQ(controller.value("answer", ""), "command_accepted") << controller.dump();
  EXPECT_EQ(controller.value("origin", "").rfind("dds:", 0), 0u) << controller.dump();
  EXPECT_EQ(bridge.stats().commands_received, 1u) << "only the controller's command arrived";
}

}  // namespace
