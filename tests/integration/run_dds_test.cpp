// `slamadapt run --dds-domain N --dds-commands` (the old spelling of --domain) end to end, on loopback only: a monitor in this process sees the
// program's state and events, and a command sent over DDS is answered and takes effect (pause).
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dds_test_util.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using namespace slamadapt::runtime;
using namespace std::chrono_literals;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
constexpr int kDomain = 63;  // this file's own domain (DDS tests use 40..79, one each)

TEST(RunDds, PublishesStateAndEventsAndTakesACommand) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  DdsMonitorOptions mo;
  mo.dds = slamadapt::test::loopback_options(kDomain);
  DdsMonitor monitor(mo);
  DdsCommander commander(slamadapt::test::loopback_options(kDomain));

  // Real time at a slow speed, so the run lasts long enough for the command to arrive mid-stream.
  const pid_t pid = slamadapt::test::spawn_program(kProgram, {"run", "--source", "synthetic:handheld?frames=150&width=160&height=120",
                           "--profiles", "none", "--realtime", "--speed", "0.5", "--quiet",
                           "--set", "volume_resolution=32", "--set", "compute_size_ratio=4",
                           "--dds-domain", std::to_string(kDomain), "--dds-commands", "--dds-config",
                           slamadapt::test::dds_loopback_file(), "--out", (dir / "out").string()},
                          dir);
  ASSERT_GT(pid, 0);

  std::uint64_t last_frames_in = 0;
  bool saw_started = false, saw_pause_accepted = false, saw_paused_state = false;
  bool sent = false;
  monitor.on_state([&](const RuntimeState& s) {
    last_frames_in = std::max<std::uint64_t>(last_frames_in, s.counters.frames_in);
    if (s.paused) saw_paused_state = true;
  });
  monitor.on_event([&](const AdaptationEvent& e) {
    if (e.kind == EventKind::kStarted) saw_started = true;
    if (e.kind == EventKind::kCommandAccepted && e.command == CommandKind::kPauseGating) {
      saw_pause_accepted = true;
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (std::chrono::steady_clock::now() < deadline && !(saw_pause_accepted && saw_paused_state)) {
    (void)monitor.poll(200ms);
    if (!sent && last_frames_in >= 5 && commander.wait_for_bridge(5s)) {
      Command c;
      c.kind = CommandKind::kPauseGating;
      c.origin = "test";
      c.id = 7;
      commander.send(c);
      sent = true;
    }
  }
  EXPECT_EQ(slamadapt::test::wait_exit(pid), 0) << "see " << dir / "stderr.txt";
  EXPECT_TRUE(saw_started) << "no 'started' event over DDS";
  EXPECT_GE(last_frames_in, 5u) << "no state with frames over DDS";
  EXPECT_TRUE(sent) << "the program's command reader never matched";
  EXPECT_TRUE(saw_pause_accepted) << "pause command not answered as accepted";
  EXPECT_TRUE(saw_paused_state) << "state never showed paused after the pause command";
  EXPECT_EQ(monitor.state_reader_status().incompatible_qos, 0u);
}

}  // namespace
