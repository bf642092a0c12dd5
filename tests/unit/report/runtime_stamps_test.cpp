// Frame stamps the runtime must survive: NaN, 1e12 and 1e300 s, a step backwards, a +1e5 s jump.
// Unusable stamps are dropped and counted with a reason and an event; a jump is reported and does
// not drain the battery; and no stamp, however long its digits, cuts or merges an output line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "recording_observer.hpp"
#include "runtime_test_fakes.hpp"
#include "slamadapt/runtime/report/outputs.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

using test::fill_frame;
using test::PipelineLog;
using test::PipelineScript;
using test::ScriptedPipeline;

struct StampRun {
  RunSummary summary;
  std::shared_ptr<test::RecordingObserver> seen = std::make_shared<test::RecordingObserver>();
};

StampRun run_stamps(const std::vector<double>& stamps, std::unique_ptr<BatteryReader> battery = {}) {
  RuntimeOptions o;
  o.block_when_full = true;
  o.switching = false;
  o.gate.mode = policies::GateMode::kEveryFrame;
  StampRun r;
  Runtime rt(o, std::make_unique<ScriptedPipeline>(PipelineScript{}, std::make_shared<PipelineLog>()),
             {}, std::move(battery));
  rt.add_observer(r.seen);
  rt.start();
  Frame f;
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    fill_frame(f, std::int64_t(i), stamps[i], 0.0);
    EXPECT_NE(rt.push(std::move(f)), PushResult::kRefused);
  }
  r.summary = rt.stop();
  return r;
}

TEST(RuntimeStamps, UnusableStampsAreDroppedCountedAndReported) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  //                                       bad  bad    bad    bad      ok     bad (backwards) ok
  const StampRun r = run_stamps({0.0, 0.033, nan, inf, 1e300, 1e12, 0.066, 0.050, 0.1});
  const FrameCounters& c = r.summary.counters;
  EXPECT_EQ(c.frames_in, 9u);
  EXPECT_EQ(c.dropped_invalid, 5u);
  EXPECT_EQ(c.processed, 4u);
  std::vector<std::int64_t> bad;
  for (const auto& d : r.seen->decisions) {
    if (d.reason == DecisionReason::kBadStamp) bad.push_back(d.index);
  }
  EXPECT_EQ(bad, (std::vector<std::int64_t>{2, 3, 4, 5, 7}));
  ASSERT_EQ(r.seen->count(EventKind::kBadStamp), 1);  // the first, then every 1000th
  for (const auto& e : r.seen->events) {
    if (e.kind == EventKind::kBadStamp) {
      EXPECT_NE(e.reason.find("frame 2"), std::string::npos) << e.reason;
      EXPECT_NE(e.reason.find("not finite"), std::string::npos) << e.reason;
    }
  }
  EXPECT_EQ(r.seen->count(EventKind::kStampJump), 0);
  EXPECT_LT(r.summary.stream_duration_s, 1.0);  // the stream's clock never saw 1e300
}

TEST(RuntimeStamps, AJumpIsReportedAndDoesNotDrainTheBattery) {
  std::vector<double> stamps;
  for (int i = 0; i < 30; ++i) stamps.push_back(i / 30.0);
  for (int i = 0; i < 30; ++i) stamps.push_back(1e5 + i / 30.0);  // a +1e5 s jump
  // 1 W idle on 1000 J: 1e5 s of idle time would empty it 100 times over.
  const StampRun r =
      run_stamps(stamps, make_battery_reader("sim:capacity_j=1000,initial=1,idle_w=1,processing_w=0"));
  EXPECT_EQ(r.summary.counters.processed, 60u);
  EXPECT_EQ(r.summary.counters.dropped_invalid, 0u);
  ASSERT_EQ(r.seen->count(EventKind::kStampJump), 1);
  for (const auto& e : r.seen->events) {
    if (e.kind == EventKind::kStampJump) {
      EXPECT_EQ(e.frame_index, 30);
      EXPECT_NE(e.reason.find("jumped by 99999 s"), std::string::npos) << e.reason;
    }
  }
  EXPECT_GT(r.summary.final_state_of_charge, 0.99);
}

TEST(RuntimeStamps, MaxStampStepIsValidated) {
  RuntimeOptions o;
  o.max_stamp_step_s = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.max_stamp_step_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(RunRecorder, OneRunPerFolderAndNothingLeftOfAnEarlierOne) {
  const auto dir = test::scratch_dir("out");
  std::ofstream(dir / "summary.json") << "{\"an\": \"earlier run\"}\n";
  std::ofstream(dir / "plot.png") << "earlier";
  {
    RunRecorder first(RunOutputPaths::in(dir.string()));
    EXPECT_FALSE(std::filesystem::exists(dir / "summary.json")) << "an earlier run's summary";
    EXPECT_FALSE(std::filesystem::exists(dir / "plot.png")) << "an earlier run's plot";
    try {
      RunRecorder second(RunOutputPaths::in(dir.string()));
      ADD_FAILURE() << "a second writer of the folder was let in";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("another slamadapt process (pid " +
                                           std::to_string(::getpid()) + ") is writing this folder"),
                std::string::npos)
          << e.what();
    }
    first.finish();
  }
  EXPECT_NO_THROW({ RunRecorder third(RunOutputPaths::in(dir.string())); })
      << "the lock ends with its run";
}

TEST(RunRecorder, StampsOfAnyLengthStayOnTheirOwnLine) {
  const auto dir = test::scratch_dir("out");
  RunRecorder recorder(RunOutputPaths::in(dir.string()));
  FramePose p;
  p.t_s = 1e300;  // "%.6f" gives 307 digits: a 256-byte buffer cut the line and merged two
  p.sequence = 0;
  p.index = 0;
  recorder.on_pose(p);
  p.t_s = 1e301;
  p.sequence = 1;
  p.index = 1;
  recorder.on_pose(p);
  recorder.finish();
  ASSERT_TRUE(recorder.write_errors().empty());
  std::ifstream in(dir / "trajectory.txt");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);  // header + two poses
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::istringstream fields(lines[i]);
    std::vector<double> v;
    for (double x; fields >> x;) v.push_back(x);
    EXPECT_EQ(v.size(), 8u) << lines[i].substr(0, 80);
  }
}

}  // namespace
}  // namespace slamadapt::runtime
