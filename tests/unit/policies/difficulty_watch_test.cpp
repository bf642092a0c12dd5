// DifficultyWatch: a component is reported once, the first time the median of a full window of
// consecutive-frame divergences is above its limit; NaN values are skipped; an infinite limit is
// never crossed.
#include "slamadapt/policies/difficulty_watch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace slamadapt::policies {
namespace {

constexpr std::size_t kW = DifficultyWatch::kWindowFrames;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(DifficultyWatch, ReportsAComponentOnceWhenTheWindowMedianPassesTheLimit) {
  DifficultyWatch watch({1.0, 0.1});
  // A full window at the limit: not above it.
  for (std::size_t i = 0; i < kW; ++i) EXPECT_FALSE(watch.push(1.0, 0.1).any()) << i;
  // Single spikes do not move the median.
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(watch.push(50.0, 0.1).any());
  // Harder frames: reported when more than half the window is above the limit.
  int at = -1;
  for (int i = 0; i < int(kW); ++i) {
    const DifficultyLeft left = watch.push(2.0, 0.1);
    EXPECT_FALSE(left.depth);
    if (left.intensity) {
      at = i;
      EXPECT_GT(left.intensity_median, 1.0);
      EXPECT_TRUE(std::isnan(left.depth_median));
      break;
    }
  }
  // The upper middle value (the 16th smallest of 30) is above the limit once 15 values are: the 5
  // spikes and 10 hard frames.
  EXPECT_EQ(at, int(kW / 2) - 5 - 1) << "reported at the frame the median passed the limit";
  for (std::size_t i = 0; i < 2 * kW; ++i) EXPECT_FALSE(watch.push(9.0, 0.1).intensity) << "once";
  // The depth component has its own window and report.
  bool depth = false;
  for (std::size_t i = 0; i < kW && !depth; ++i) depth = watch.push(9.0, 0.5).depth;
  EXPECT_TRUE(depth);
}

TEST(DifficultyWatch, NeedsAFullWindowOfMeasuredFrames) {
  DifficultyWatch watch({1.0, 1.0});
  for (std::size_t i = 0; i + 1 < kW; ++i) {
    EXPECT_FALSE(watch.push(5.0, kNaN).any());
    EXPECT_FALSE(watch.push(kNaN, kNaN).any()) << "NaN is not a measurement";
  }
  EXPECT_TRUE(watch.push(5.0, kNaN).intensity) << "the 30th measured frame fills the window";
}

TEST(DifficultyWatch, AnInfiniteOrNaNLimitIsNeverCrossed) {
  DifficultyWatch watch({std::numeric_limits<double>::infinity(), kNaN});
  for (std::size_t i = 0; i < 3 * kW; ++i) EXPECT_FALSE(watch.push(1e300, 1e300).any());
}

}  // namespace
}  // namespace slamadapt::policies
