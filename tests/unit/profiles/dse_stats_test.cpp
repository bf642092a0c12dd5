// Series statistics (Table I conventions) and Spearman rank correlation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "slamadapt/profiles/dse_stats.hpp"

namespace slamadapt::profiles {
namespace {

TEST(DseStats, PercentilesInterpolateLinearlyAsNumpy) {
  const std::vector<double> v{4, 1, 3, 2};
  const SeriesStats s = summarize(v);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.variance, 1.25);  // population variance
  EXPECT_DOUBLE_EQ(s.p50, 2.5);
  EXPECT_DOUBLE_EQ(s.p95, 3.85);       // numpy.percentile([1,2,3,4], 95)
  EXPECT_DOUBLE_EQ(s.p99, 3.97);
}

TEST(DseStats, NonFiniteValuesAreCountedNotSummarised) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> v{1.0, nan, 3.0, std::numeric_limits<double>::infinity()};
  const SeriesStats s = summarize(v);
  EXPECT_EQ(s.count, 2u);
  EXPECT_EQ(s.non_finite, 2u);
  EXPECT_DOUBLE_EQ(s.max, 3.0);
  EXPECT_TRUE(std::isnan(summarize(std::vector<double>{}).max));
}

TEST(DseStats, StatisticByName) {
  const SeriesStats s = summarize(std::vector<double>{1, 2, 3});
  EXPECT_DOUBLE_EQ(statistic(s, "max"), 3.0);
  EXPECT_DOUBLE_EQ(statistic(s, "mean"), 2.0);
  EXPECT_THROW((void)statistic(s, "p42"), std::invalid_argument);
}

TEST(DseStats, AverageRanksShareTies) {
  const std::vector<double> v{10, 20, 20, 5};
  const std::vector<double> r = average_ranks(v);
  EXPECT_EQ(r, (std::vector<double>{2, 3.5, 3.5, 1}));
}

TEST(DseStats, SpearmanIsOneForMonotoneAndMinusOneForReversed) {
  const std::vector<double> x{1, 2, 3, 4, 5};
  const std::vector<double> y{1, 4, 9, 16, 100};  // monotone, not linear
  const std::vector<double> z{5, 4, 3, 2, 1};
  EXPECT_DOUBLE_EQ(spearman(x, y), 1.0);
  EXPECT_DOUBLE_EQ(spearman(x, z), -1.0);
}

TEST(DseStats, SpearmanMatchesTheTextbookFormulaWithoutTies) {
  // rho = 1 - 6 sum d^2 / (n (n^2 - 1)) when there are no ties.
  const std::vector<double> x{86, 97, 99, 100, 101, 103, 106, 110, 112, 113};
  const std::vector<double> y{2, 20, 28, 27, 50, 29, 7, 17, 6, 12};
  EXPECT_NEAR(spearman(x, y), -0.175757575, 1e-8);
}

TEST(DseStats, SpearmanIsUndefinedForConstantOrTinyInput) {
  EXPECT_TRUE(std::isnan(spearman(std::vector<double>{1, 2}, std::vector<double>{1, 2})));
  EXPECT_TRUE(std::isnan(spearman(std::vector<double>{1, 2, 3}, std::vector<double>{2, 2, 2})));
}

}  // namespace
}  // namespace slamadapt::profiles
