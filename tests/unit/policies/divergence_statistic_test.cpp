// The shared divergence statistic (switcher and DSE) against a brute-force oracle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "slamadapt/policies/divergence_statistic.hpp"
#include "slamadapt/policies/profile_switcher.hpp"

namespace slamadapt::policies {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Sort the non-NaN values of the last w, take the ceil(q m)-th smallest.
double oracle(const std::vector<double>& series, std::size_t n, int w, double q) {
  std::vector<double> v;
  for (std::size_t i = n + 1 > std::size_t(w) ? n + 1 - std::size_t(w) : 0; i <= n; ++i) {
    if (!std::isnan(series[i])) v.push_back(series[i]);
  }
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const auto rank = std::size_t(std::ceil(q * double(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

TEST(RunningStatistic, MatchesSortedWindowOracleOnSeededSeries) {
  std::mt19937 rng(7);
  std::lognormal_distribution<double> value(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const int w : {1, 2, 5, 9, 64}) {
    for (const double q : {0.1, 0.5, 0.75, 1.0}) {
      RunningStatistic s(StatisticSpec{DivergenceStatistic::kWindowQuantile, w, q});
      std::vector<double> series;
      for (std::size_t n = 0; n < 300; ++n) {
        series.push_back(u(rng) < 0.1 ? kNaN : value(rng));
        const double got = s.push(series.back());
        const double want = oracle(series, n, w, q);
        if (std::isnan(want)) {
          EXPECT_TRUE(std::isnan(got)) << "w " << w << " q " << q << " n " << n;
        } else {
          EXPECT_EQ(got, want) << "w " << w << " q " << q << " n " << n;
        }
      }
    }
  }
}

TEST(RunningStatistic, RawIsEachValueAndResetForgets) {
  RunningStatistic raw(StatisticSpec{DivergenceStatistic::kRaw, 5, 0.75});
  EXPECT_EQ(raw.push(0.3), 0.3);
  EXPECT_TRUE(std::isnan(raw.push(kNaN)));
  RunningStatistic q(StatisticSpec{});
  (void)q.push(5.0);
  q.reset();
  EXPECT_TRUE(std::isnan(q.value()));
  EXPECT_EQ(q.push(1.0), 1.0);
}

TEST(StatisticSpec, NameRoundTripsAndBadSpecsAreNamed) {
  for (const StatisticSpec spec : {StatisticSpec{}, StatisticSpec{DivergenceStatistic::kRaw, 5, 0.75},
                                   StatisticSpec{DivergenceStatistic::kWindowQuantile, 9, 0.5}}) {
    const auto back = StatisticSpec::parse(spec.name());
    ASSERT_TRUE(back) << spec.name();
    EXPECT_TRUE(back->same_as(spec)) << spec.name();
  }
  EXPECT_EQ(StatisticSpec{}.name(), "q0.75w5");
  EXPECT_FALSE(StatisticSpec::parse("q1.5w5"));
  EXPECT_FALSE(StatisticSpec::parse("q0.5w0"));
  EXPECT_FALSE(StatisticSpec::parse("max"));
  const StatisticSpec bad{DivergenceStatistic::kWindowQuantile, 65, 0.0};
  EXPECT_NE(bad.problems("X").find("X.window_frames = 65"), std::string::npos);
  EXPECT_NE(bad.problems("X").find("X.quantile = 0"), std::string::npos);
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

// The switcher's s is the shared statistic, value for value.
TEST(RunningStatistic, IsWhatTheSwitcherCompares) {
  SwitcherOptions options;
  options.window_frames = 4;
  options.quantile = 0.5;
  ProfilePoint p;
  p.name = "only";
  p.ms_bound = {1e9, 1e9};
  p.metrics.ate_m = 0.01;
  p.metrics.time_per_frame_ms = 10.0;
  ProfileSwitcher switcher({p}, ApplicationTargets{}, options);
  DivergenceTracker tracker(options.statistic_spec());
  std::mt19937 rng(3);
  std::exponential_distribution<double> value(2.0);
  for (int n = 0; n < 100; ++n) {
    const Divergence d{value(rng), value(rng)};
    const SwitchDecision decision = switcher.update(0.1 * n, d);
    const Divergence s = tracker.push(d);
    EXPECT_EQ(decision.statistic.intensity, s.intensity);
    EXPECT_EQ(decision.statistic.depth, s.depth);
  }
}

TEST(DivergenceStride, NamesRoundTrip) {
  for (const auto stride : {DivergenceStride::kKept, DivergenceStride::kConsecutive}) {
    EXPECT_EQ(parse_divergence_stride(to_string(stride)), stride);
  }
  EXPECT_FALSE(parse_divergence_stride("every"));
  EXPECT_EQ(parse_divergence_statistic("window_quantile"), DivergenceStatistic::kWindowQuantile);
}

}  // namespace
}  // namespace slamadapt::policies
