// concat: plays sources back to back as one stream (runtime/sources/src/concat_source.cpp): time
// continuous, indices continuous, pacing and max_frames of the whole stream, bad lists refused.
#include <gtest/gtest.h>

#include "slamadapt/runtime/sources/sources.hpp"
#include "source_pull.hpp"

namespace slamadapt::runtime {
namespace {

using test::pull_all;

constexpr const char* kTwoParts =
    "concat:synthetic:handheld?frames=5&width=64,synthetic:drone?frames=4&width=64";

TEST(ConcatSource, PlaysThePartsBackToBackWithContinuousTimeAndIndices) {
  const auto source = open_source(kTwoParts);
  const SourceInfo& info = source->info();
  ASSERT_TRUE(info.frame_count.has_value());
  EXPECT_EQ(*info.frame_count, 9);
  EXPECT_EQ(info.width, 64);
  EXPECT_TRUE(info.has_ground_truth);
  EXPECT_NE(info.description.find("concat of 2 sources"), std::string::npos) << info.description;

  const test::Pulled p = pull_all(*source);
  ASSERT_EQ(p.t.size(), 9u);
  for (std::size_t i = 0; i < p.t.size(); ++i) EXPECT_EQ(p.index[i], std::int64_t(i));
  // Both synthetic parts start at t = 0: the second is shifted to one period (1/30 s) after the
  // first part's last frame, so the whole stream is evenly spaced.
  for (std::size_t i = 1; i < p.t.size(); ++i) EXPECT_NEAR(p.t[i] - p.t[i - 1], 1.0 / 30.0, 1e-9) << i;
  EXPECT_EQ(source->counters().delivered, 9);
}

TEST(ConcatSource, APartThatWouldGoBackInTimeIsShiftedByOnePeriodOfThePreviousPart) {
  // Part 1 at 1 Hz has stamps 0, 1, 2; part 2 at 2 Hz starts at 0 again, so it moves to one period
  // of part 1 after part 1's last frame (3 s) and keeps its own spacing (3.5 s).
  const auto source =
      open_source("concat:synthetic:vacuum?frames=3&width=32&rate=1,synthetic:vacuum?frames=2&width=32&rate=2");
  const test::Pulled p = pull_all(*source);
  ASSERT_EQ(p.t.size(), 5u);
  EXPECT_DOUBLE_EQ(p.t[2], 2.0);
  EXPECT_DOUBLE_EQ(p.t[3], 3.0);
  EXPECT_DOUBLE_EQ(p.t[4], 3.5);
}

TEST(ConcatSource, MaxFramesBoundsTheWholeStream) {
  SourceOptions o;
  o.max_frames = 7;
  const auto source = open_source(kTwoParts, o);
  EXPECT_EQ(*source->info().frame_count, 7);
  EXPECT_EQ(pull_all(*source).t.size(), 7u);
}

TEST(ConcatSource, RealTimePlaybackPacesTheWholeStream) {
  SourceOptions o;
  o.playback = PlaybackMode::kRealTime;
  o.speed = 20.0;  // 9 frames at 30 Hz in ~15 ms
  o.queue_capacity = 16;
  const auto source = open_source(kTwoParts, o);
  const test::Pulled p = pull_all(*source);
  EXPECT_EQ(p.t.size() + std::size_t(source->counters().untaken), 9u);
}

TEST(ConcatSource, BadListsAreRefusedNamingThePart) {
  const auto message = [](const std::string& uri) {
    try {
      (void)open_source(uri);
    } catch (const SourceError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("concat:synthetic:handheld?frames=2").find("at least two parts"), std::string::npos);
  EXPECT_NE(message("concat:synthetic:handheld?frames=2,,synthetic:drone").find("empty part"),
            std::string::npos);
  EXPECT_NE(message("concat:synthetic:handheld?frames=2,concat:a,b").find("itself a concat"),
            std::string::npos);
  const std::string paced = message("concat:synthetic:handheld?frames=2,synthetic:drone?playback=realtime");
  EXPECT_NE(paced.find("'playback'"), std::string::npos) << paced;
  EXPECT_NE(paced.find("--realtime"), std::string::npos) << paced;
  const std::string sizes = message("concat:synthetic:handheld?frames=2&width=64,synthetic:drone?frames=2&width=32");
  EXPECT_NE(sizes.find("synthetic:drone?frames=2&width=32"), std::string::npos) << sizes;
  EXPECT_NE(sizes.find("one image size"), std::string::npos) << sizes;
  EXPECT_NE(message("concat:synthetic:handheld?frames=2,nosuch:x").find("unknown scheme"),
            std::string::npos);
}

}  // namespace
}  // namespace slamadapt::runtime
