// loop: plays a cached source forward and back without end (runtime/sources/src/loop_source.cpp):
// the frames shown follow 0..K-1..0, stamps and indices run on, max_frames bounds it, bad parts
// are refused naming them.
#include <gtest/gtest.h>

#include <chrono>

#include "slamadapt/runtime/sources/sources.hpp"
#include "source_pull.hpp"

namespace slamadapt::runtime {
namespace {

using test::pull_all;

constexpr const char* kLoop = "loop:synthetic:handheld?frames=4&width=32";

TEST(LoopSource, PlaysTheCachedFramesForwardAndBackWithStampsThatRunOn) {
  SourceOptions o;
  o.max_frames = 11;
  const auto loop = open_source(kLoop, o);
  EXPECT_EQ(loop->info().width, 32);
  EXPECT_NE(loop->info().description.find("loop of 4 frames"), std::string::npos) << loop->info().description;
  const auto part = open_source("synthetic:handheld?frames=4&width=32");
  std::vector<Frame> originals(4);
  for (Frame& f : originals) ASSERT_EQ(part->next(f).status, PullStatus::kFrame);

  const std::size_t expected[] = {0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 2};
  Frame f;
  for (std::int64_t n = 0; n < 11; ++n) {
    ASSERT_EQ(loop->next(f).status, PullStatus::kFrame) << n;
    EXPECT_EQ(f.index, n);
    EXPECT_NEAR(f.t_s, double(n) / 30.0, 1e-12);
    const Frame& shown = originals[expected[n]];
    EXPECT_EQ(f.depth_m.pixels, shown.depth_m.pixels) << "frame " << n << " should show frame " << expected[n];
    ASSERT_TRUE(f.T_world_cam_gt && shown.T_world_cam_gt);
    EXPECT_TRUE(f.T_world_cam_gt->isApprox(*shown.T_world_cam_gt));
  }
  EXPECT_EQ(loop->next(f).status, PullStatus::kEnd);
  EXPECT_EQ(loop->counters().delivered, 11);
}

TEST(LoopSource, WithoutMaxFramesItDoesNotEnd) {
  const auto loop = open_source(kLoop);
  EXPECT_FALSE(loop->info().frame_count.has_value());
  Frame f;
  for (int n = 0; n < 1000; ++n) ASSERT_EQ(loop->next(f).status, PullStatus::kFrame) << n;
}

TEST(LoopSource, RealTimePlaybackPacesTheLoop) {
  SourceOptions o;
  o.playback = PlaybackMode::kRealTime;
  o.speed = 10.0;  // 12 frames at 30 Hz in ~37 ms
  o.max_frames = 12;
  o.queue_capacity = 16;
  const auto loop = open_source(kLoop, o);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(pull_all(*loop).frames, 12);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(30));
}

TEST(LoopSource, BadPartsAreRefusedNamingThePart) {
  const auto message = [](const std::string& uri) {
    try {
      (void)open_source(uri);
    } catch (const SourceError& e) {
      return std::string(e.what());
    }
    return std::string("(opened)");
  };
  EXPECT_NE(message("loop:").find("expected loop:SRC"), std::string::npos);
  EXPECT_NE(message("loop:loop:synthetic:handheld").find("may not itself be a loop"), std::string::npos);
  EXPECT_NE(message("loop:synthetic:handheld?frames=1").find("gave 1 usable frame"), std::string::npos);
  EXPECT_NE(message("loop:synthetic:handheld?frames=4&speed=2").find("pacing belongs"), std::string::npos);
  EXPECT_NE(message("loop:synthetic:handheld?frames=1100&width=16").find("more than 1024 frames"),
            std::string::npos);
  EXPECT_NE(message("loop:nosuch:x").find("unknown scheme"), std::string::npos);
}

}  // namespace
}  // namespace slamadapt::runtime
