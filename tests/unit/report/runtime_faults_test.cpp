// Faults around the runtime, each with a RunRecorder writing the real files: a SLAM pipeline that
// throws, stalls or returns a NaN pose (the scripted pipeline of runtime_test_fakes.hpp), and a
// battery whose sysfs folder disappears mid-run. The runtime must survive each, say so in
// events.jsonl, and lose no output: one frames.csv row per frame, a trajectory that parses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "runtime_test_fakes.hpp"
#include "slamadapt/runtime/report/outputs.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/slam/trajectory.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

namespace fs = std::filesystem;
using test::fill_frame;
using test::PipelineLog;
using test::PipelineScript;
using test::ScriptedPipeline;

std::vector<std::string> lines_of(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<nlohmann::json> events_of(const fs::path& dir) {
  std::vector<nlohmann::json> events;
  for (const auto& line : lines_of(dir / "events.jsonl")) events.push_back(nlohmann::json::parse(line));
  return events;
}

int count_kind(const std::vector<nlohmann::json>& events, const std::string& kind) {
  int n = 0;
  for (const auto& e : events) n += e.at("kind") == kind;
  return n;
}

struct RecordedRun {
  fs::path dir;
  RunSummary summary;
};

/// Pushes `frames` frames (30 Hz, every frame kept) through a Runtime with a RunRecorder in `dir`.
RecordedRun run_recorded(const fs::path& dir, const PipelineScript& script, int frames,
                         std::unique_ptr<BatteryReader> battery = nullptr,
                         const std::function<void(int)>& before_frame = {}) {
  RuntimeOptions o;
  o.block_when_full = true;
  o.switching = false;
  o.gate.mode = policies::GateMode::kEveryFrame;
  o.slam_watchdog_timeout_s = 0.1;
  auto log = std::make_shared<PipelineLog>();
  Runtime rt(o, std::make_unique<ScriptedPipeline>(script, log), {}, std::move(battery));
  auto recorder = std::make_shared<RunRecorder>(RunOutputPaths::in(dir.string()));
  rt.add_observer(recorder);
  rt.start();
  Frame f;
  for (int i = 0; i < frames; ++i) {
    if (before_frame) before_frame(i);
    fill_frame(f, i, i / 30.0, 0.0);
    EXPECT_NE(rt.push(std::move(f)), PushResult::kRefused);
  }
  RecordedRun r{dir, rt.stop()};
  recorder->finish();
  EXPECT_TRUE(recorder->write_errors().empty());
  return r;
}

/// frames.csv has a row for every frame and the trajectory parses without a NaN.
void expect_no_output_lost(const RecordedRun& r, int frames) {
  EXPECT_EQ(lines_of(r.dir / "frames.csv").size(), std::size_t(frames) + 1);  // + header
  const slam::Trajectory est = slam::read_tum_trajectory((r.dir / "trajectory.txt").string());
  EXPECT_GE(est.size(), std::size_t(frames) - 2);
  for (const auto& p : est) EXPECT_TRUE(p.t_world_cam.allFinite()) << "t = " << p.t_s;
}

TEST(RuntimeFaults, ThrowingPipelineIsReportedRestartedAndLosesNoOutput) {
  PipelineScript script;
  script.throw_on_index = 5;
  const RecordedRun r = run_recorded(test::scratch_dir("out"), script, 30);
  EXPECT_EQ(r.summary.counters.slam_failures, 1u);
  EXPECT_EQ(r.summary.pipeline_restarts, 1u);
  const auto events = events_of(r.dir);
  EXPECT_EQ(count_kind(events, "slam_fault"), 1);
  EXPECT_EQ(count_kind(events, "pipeline_restarted"), 1);
  expect_no_output_lost(r, 30);
}

TEST(RuntimeFaults, StalledPipelineIsReportedRestartedAndLosesNoOutput) {
  PipelineScript script;
  script.stall_on_index = 8;
  script.stall_ms = 400;  // the watchdog fires at 100 ms
  const RecordedRun r = run_recorded(test::scratch_dir("out"), script, 30);
  EXPECT_EQ(r.summary.counters.slam_failures, 1u);
  const auto events = events_of(r.dir);
  ASSERT_GE(count_kind(events, "slam_fault"), 1);
  bool named_stall = false;
  for (const auto& e : events) {
    named_stall |= e.at("kind") == "slam_fault" &&
                   e.at("reason").get<std::string>().find("stall") != std::string::npos;
  }
  EXPECT_TRUE(named_stall);
  expect_no_output_lost(r, 30);
}

TEST(RuntimeFaults, NanPoseIsAFaultAndNeverReachesTheTrajectory) {
  PipelineScript script;
  script.nan_pose_on_index = 6;
  const RecordedRun r = run_recorded(test::scratch_dir("out"), script, 30);
  EXPECT_EQ(r.summary.counters.slam_failures, 1u);
  EXPECT_EQ(r.summary.pipeline_restarts, 1u);
  const auto events = events_of(r.dir);
  ASSERT_EQ(count_kind(events, "slam_fault"), 1);
  for (const auto& e : events) {
    if (e.at("kind") == "slam_fault") {
      EXPECT_NE(e.at("reason").get<std::string>().find("not finite"), std::string::npos);
      EXPECT_EQ(e.at("frame_index"), 6);
    }
  }
  for (const auto& line : lines_of(r.dir / "trajectory.txt")) {
    EXPECT_EQ(line.find("nan"), std::string::npos) << line;
  }
  expect_no_output_lost(r, 30);
}

TEST(RuntimeFaults, BatteryThatDisappearsFallsBackAndTheRunGoesOn) {
  const fs::path battery_dir = test::scratch_dir("BAT0");
  std::ofstream(battery_dir / "capacity") << "80\n";
  SysfsBatteryOptions bo;
  bo.path = battery_dir.string();
  bo.poll_period_s = 0.1;  // stream seconds
  bo.stale_after_s = 0.5;
  const int frames = 90;   // 3 s of stream; the folder goes at 1 s
  const RecordedRun r = run_recorded(test::scratch_dir("out"), PipelineScript{}, frames,
                                     make_sysfs_battery(bo), [&](int i) {
                                       if (i == 30) fs::remove_all(battery_dir);
                                     });
  const auto events = events_of(r.dir);
  ASSERT_EQ(count_kind(events, "battery_fallback"), 1);
  for (const auto& e : events) {
    if (e.at("kind") == "battery_fallback") {
      EXPECT_NE(e.at("reason").get<std::string>().find("battery reading failed"), std::string::npos);
    }
  }
  EXPECT_EQ(r.summary.counters.processed, std::uint64_t(frames));
  expect_no_output_lost(r, frames);
}

}  // namespace
}  // namespace slamadapt::runtime
