// Source plumbing: real-time playback (keeps the recorded rate, drops and counts what the consumer
// does not take), writing any source as a TUM folder and reading it back, option parsing, OpenNI2
// errors.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "slamadapt/runtime/sources/realtime_source.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/runtime/sources/tum_writer.hpp"
#include "test_data.hpp"

// The OpenNI2 drivers (libPS1080, libPSLink) leak a few bytes when a device open fails; not ours.
extern "C" const char* __lsan_default_suppressions() { return "leak:libPS1080\nleak:libPSLink\n"; }

namespace slamadapt::runtime {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Small frames so that producing them costs far less than the 33 ms between them, even under ASan.
constexpr const char* kSmallScene = "synthetic:handheld?width=32&height=24&noise=0";

TEST(RealTimePlayback, KeepsTheRecordedRate) {
  SourceOptions options;
  options.playback = PlaybackMode::kRealTime;
  options.queue_capacity = 16;  // a fast consumer never lets it fill
  auto source = open_source(std::string(kSmallScene) + "&frames=46", options);
  Frame frame;
  std::vector<double> arrival_s, stamp_s;
  const auto t0 = Clock::now();
  while (source->next(frame).status == PullStatus::kFrame) {
    arrival_s.push_back(seconds_since(t0));
    stamp_s.push_back(frame.t_s);
  }
  ASSERT_EQ(arrival_s.size(), 46u);
  // 45 intervals of 1/30 s = 1.5 s. The span matches within 10 % + 0.1 s, and the arrival offsets
  // from the schedule spread by less than 0.25 s: tolerances for a loaded 2-core machine under
  // ASan, where producer and consumer are sometimes descheduled.
  const double span = arrival_s.back() - arrival_s.front();
  EXPECT_NEAR(span, stamp_s.back() - stamp_s.front(), 0.1 * 1.5 + 0.1);
  double max_offset = -1e9, min_offset = 1e9;
  for (std::size_t k = 0; k < arrival_s.size(); ++k) {
    const double offset = (arrival_s[k] - arrival_s[0]) - (stamp_s[k] - stamp_s[0]);
    max_offset = std::max(max_offset, offset);
    min_offset = std::min(min_offset, offset);
  }
  EXPECT_LT(max_offset - min_offset, 0.25);
  EXPECT_EQ(source->counters().delivered, 46);
  EXPECT_EQ(source->counters().untaken, 0);
  EXPECT_EQ(source->next(frame).status, PullStatus::kEnd);
  EXPECT_EQ(source->next(frame).status, PullStatus::kEnd);
}

TEST(RealTimePlayback, SpeedFactorScalesTheSchedule) {
  SourceOptions options;
  options.playback = PlaybackMode::kRealTime;
  options.speed = 4.0;
  options.queue_capacity = 64;
  auto source = open_source(std::string(kSmallScene) + "&frames=61", options);  // 2 s of stream
  Frame frame;
  Clock::time_point first;
  int n = 0;
  while (source->next(frame).status == PullStatus::kFrame) {
    if (n++ == 0) first = Clock::now();
  }
  EXPECT_EQ(n, 61);
  // 2 s of stream at x4 = 0.5 s from the first frame's slot to the last; the first frame may be
  // taken a little late on a loaded machine, so allow 10% below, and it is clearly faster than x1.
  const double span = seconds_since(first);
  EXPECT_GT(span, 0.45);
  EXPECT_LT(span, 1.2);
}

TEST(RealTimePlayback, SlowConsumerLosesFramesAndTheyAreCounted) {
  SourceOptions options;
  options.playback = PlaybackMode::kRealTime;
  options.queue_capacity = 2;
  const int total = 30;  // 1 s
  auto source = open_source(std::string(kSmallScene) + "&frames=" + std::to_string(total), options);
  Frame frame;
  std::vector<std::int64_t> indices;
  while (source->next(frame).status == PullStatus::kFrame) {
    indices.push_back(frame.index);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // 3 frame times per frame
  }
  const SourceCounters c = source->counters();
  EXPECT_EQ(c.delivered, std::int64_t(indices.size()));
  EXPECT_EQ(c.delivered + c.untaken, total) << "every frame is either taken or counted as untaken";
  EXPECT_GT(c.untaken, total / 2);
  // Taken frames are in order, and the newest ones survive (drop-oldest): the last frame arrives.
  EXPECT_TRUE(std::is_sorted(indices.begin(), indices.end()));
  EXPECT_EQ(indices.back(), total - 1);
}

TEST(RealTimePlayback, AConsumerThatStartsLateLosesNoFramesToItsStartUp) {
  SourceOptions options;
  options.playback = PlaybackMode::kRealTime;
  options.queue_capacity = 8;
  const int total = 12;
  auto source = open_source(std::string(kSmallScene) + "&frames=" + std::to_string(total), options);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // 18 frame times before the first pull
  Frame frame;
  int taken = 0;
  while (source->next(frame).status == PullStatus::kFrame) ++taken;
  EXPECT_EQ(taken, total);
  EXPECT_EQ(source->counters().untaken, 0) << "the clock started before the consumer did";
}

TEST(RealTimePlayback, DestroyingMidStreamJoinsPromptly) {
  SourceOptions options;
  options.playback = PlaybackMode::kRealTime;
  const auto t0 = Clock::now();
  {
    auto source = open_source(std::string(kSmallScene) + "&frames=100000", options);
    Frame frame;
    ASSERT_EQ(source->next(frame).status, PullStatus::kFrame);
  }
  EXPECT_LT(seconds_since(t0), 1.0);
}

TEST(TumWriter, RoundTripsASyntheticRunThroughTheTumSource) {
  const auto dir = test::scratch_dir("roundtrip");
  auto synthetic = open_source("synthetic:drone?width=160&height=120&frames=6&seed=3");
  const RecordResult recorded = record_to_tum(*synthetic, dir, -1, true);
  EXPECT_EQ(recorded.frames_written, 6);
  EXPECT_EQ(recorded.frames_skipped, 0);

  auto original = open_source("synthetic:drone?width=160&height=120&frames=6&seed=3");
  auto reread = open_source("tum:" + dir.string());
  EXPECT_EQ(*reread->info().frame_count, 6);
  EXPECT_TRUE(reread->info().has_ground_truth);
  EXPECT_DOUBLE_EQ(reread->info().intrinsics.fx, original->info().intrinsics.fx);
  EXPECT_DOUBLE_EQ(reread->info().intrinsics.cy, original->info().intrinsics.cy);
  Frame a, b;
  for (int k = 0; k < 6; ++k) {
    ASSERT_EQ(original->next(a).status, PullStatus::kFrame);
    ASSERT_EQ(reread->next(b).status, PullStatus::kFrame) << k;
    EXPECT_NEAR(a.t_s, b.t_s, 1e-6);
    EXPECT_EQ(a.intensity.pixels, b.intensity.pixels) << "grey is BT.601 both ways";
    ASSERT_EQ(b.colour.size(), a.colour.size());
    for (std::size_t i = 0; i < a.colour.size(); ++i) {
      ASSERT_EQ(a.colour.pixels[i].g, b.colour.pixels[i].g);
    }
    double worst = 0.0;
    for (std::size_t i = 0; i < a.depth_m.size(); ++i) {
      const float za = a.depth_m.pixels[i], zb = b.depth_m.pixels[i];
      ASSERT_EQ(valid_depth(za), valid_depth(zb)) << i;
      if (valid_depth(za)) worst = std::max(worst, double(std::abs(za - zb)));
    }
    EXPECT_LE(worst, 1.0001e-4) << "depth is stored in 1/5000 m steps";
    ASSERT_TRUE(b.T_world_cam_gt.has_value());
    EXPECT_TRUE(a.T_world_cam_gt->isApprox(*b.T_world_cam_gt, 1e-8));
  }
  EXPECT_EQ(reread->next(b).status, PullStatus::kEnd);
}

TEST(TumWriter, RefusesToOverwriteASequence) {
  const auto dir = test::scratch_dir("overwrite");
  { TumWriter first(dir); }
  EXPECT_THROW(TumWriter second(dir), SourceError);
  EXPECT_NO_THROW(TumWriter third(dir, true));
}

TEST(TumWriter, TwoWritersOfOneFolderAtOnceAreRefused) {
  const auto dir = test::scratch_dir("two_writers");
  TumWriter first(dir, true);
  try {
    TumWriter second(dir, true);
    ADD_FAILURE() << "a second writer of the folder was let in";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("is writing this folder"), std::string::npos) << e.what();
  }
}

TEST(TumSource, APoseWithoutOrientationHasNoGroundTruthAndANon43ImageIsWarnedAbout) {
  const auto dir = test::scratch_dir("gt_zero_q");
  auto synthetic = open_source("synthetic:handheld?width=160&height=90&frames=4&seed=3");
  ASSERT_EQ(record_to_tum(*synthetic, dir, -1, true).frames_written, 4);
  {
    // TUM's tools read "qx qy qz qw = 0 0 0 0" as a pose without orientation.
    std::ifstream in(dir / "groundtruth.txt");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    for (std::string& line : lines) {
      if (line.empty() || line[0] == '#') continue;
      line = line.substr(0, line.find(' ')) + " 0.1 0.2 0.3 0 0 0 0";
      break;
    }
    std::ofstream out(dir / "groundtruth.txt");
    for (const std::string& line : lines) out << line << '\n';
  }
  auto reread = open_source("tum:" + dir.string());
  std::string warnings;
  for (const std::string& w : reread->info().warnings) warnings += w + "\n";
  EXPECT_NE(warnings.find("1 ground-truth pose(s) with quaternion 0 0 0 0"), std::string::npos)
      << warnings;
  EXPECT_NE(warnings.find("images are 160x90, not 4:3"), std::string::npos) << warnings;
  Frame f;
  ASSERT_EQ(reread->next(f).status, PullStatus::kFrame);
  EXPECT_FALSE(f.T_world_cam_gt.has_value()) << "never the identity";
  ASSERT_EQ(reread->next(f).status, PullStatus::kFrame);
  EXPECT_TRUE(f.T_world_cam_gt.has_value());
}

TEST(TumWriter, RejectsStampsGoingBack) {
  const auto dir = test::scratch_dir("stamps");
  TumWriter writer(dir);
  Frame f;
  f.intensity = IntensityImage(4, 4, 10);
  f.depth_m = DepthImage(4, 4, 1.0f);
  f.t_s = 2.0;
  writer.write(f);
  f.t_s = 1.0;
  EXPECT_THROW(writer.write(f), SourceError);
}

TEST(SourceOptions, ValidateNamesTheField) {
  SourceOptions o;
  EXPECT_NO_THROW(o.validate());
  o.speed = 0.0;
  try {
    o.validate();
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("speed"), std::string::npos);
  }
  o = {};
  o.queue_capacity = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.max_difference_s = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(IntrinsicsPresets, HaveTheDocumentedValues) {
  EXPECT_DOUBLE_EQ(calibration_of(IntrinsicsPreset::kTumRecommended).intrinsics.fx, 525.0);
  EXPECT_FALSE(calibration_of(IntrinsicsPreset::kTumRecommended).has_distortion());
  const Calibration fr1 = calibration_of(IntrinsicsPreset::kFreiburg1);
  EXPECT_DOUBLE_EQ(fr1.intrinsics.fy, 516.5);
  EXPECT_DOUBLE_EQ(fr1.k3, 1.1633);
  EXPECT_DOUBLE_EQ(calibration_of(IntrinsicsPreset::kFreiburg2).intrinsics.cx, 325.1);
  EXPECT_DOUBLE_EQ(calibration_of(IntrinsicsPreset::kFreiburg3).intrinsics.fy, 539.2);
  const Calibration icl = calibration_of(IntrinsicsPreset::kIclNuim);
  EXPECT_DOUBLE_EQ(icl.intrinsics.fx, 481.20);
  EXPECT_DOUBLE_EQ(icl.intrinsics.fy, 480.00);  // |fy|: see docs/sources.md on ICL's -480
  EXPECT_EQ(parse_intrinsics_preset("fr2"), IntrinsicsPreset::kFreiburg2);
  EXPECT_FALSE(parse_intrinsics_preset("fr4").has_value());
  EXPECT_THROW((void)calibration_of(IntrinsicsPreset::kAuto), std::invalid_argument);
}

TEST(OpenNi2Source, MissingDeviceOrFileIsAClearError) {
  for (const std::string uri : {"openni2:/no/such/recording.oni", "openni2:not-a-device-uri"}) {
    try {
      (void)open_source(uri);
      ADD_FAILURE() << uri << " opened";
    } catch (const SourceError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(uri), std::string::npos) << what;
      if (openni2_supported()) {
        EXPECT_TRUE(what.find("does not exist") != std::string::npos ||
                    what.find("cannot open") != std::string::npos)
            << what;
      } else {
        EXPECT_NE(what.find("without OpenNI2"), std::string::npos) << what;
      }
    }
  }
}

}  // namespace
}  // namespace slamadapt::runtime
