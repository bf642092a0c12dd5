// The paired significance test of the active-SLAM comparison, against a published value and a
// brute-force enumeration of all sign assignments.
#include "slamadapt/runtime/lab/active_compare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace slamadapt::runtime {
namespace {

/// Two-sided p by enumerating all 2^n sign assignments of the observed |d| ranks (mid-ranks).
double brute_force_p(const std::vector<double>& d) {
  std::vector<double> nz;
  for (double x : d)
    if (x != 0.0) nz.push_back(x);
  const int n = int(nz.size());
  std::vector<double> rank(nz.size());
  for (int i = 0; i < n; ++i) {
    int less = 0, equal = 0;
    for (int j = 0; j < n; ++j) {
      less += std::abs(nz[j]) < std::abs(nz[i]);
      equal += std::abs(nz[j]) == std::abs(nz[i]);
    }
    rank[i] = less + (equal + 1) / 2.0;
  }
  double w = 0.0;
  for (int i = 0; i < n; ++i)
    if (nz[i] > 0) w += rank[i];
  long lower = 0, upper = 0;
  for (long mask = 0; mask < (1L << n); ++mask) {
    double s = 0.0;
    for (int i = 0; i < n; ++i)
      if (mask >> i & 1) s += rank[i];
    lower += s <= w + 1e-9;
    upper += s >= w - 1e-9;
  }
  return std::min(1.0, 2.0 * double(std::min(lower, upper)) / double(1L << n));
}

TEST(WilcoxonSignedRank, MatchesDarwinsDataAsPublished) {
  // Fisher's example of Darwin's paired plant heights (differences); scipy.stats.wilcoxon gives
  // statistic 24 and the exact p = 0.041259765625.
  const std::vector<double> d{6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75};
  const std::vector<double> zero(d.size(), 0.0);
  const SignedRankResult r = wilcoxon_signed_rank(d, zero);
  EXPECT_EQ(r.n, 15);
  EXPECT_EQ(r.positive, 13);
  EXPECT_DOUBLE_EQ(r.w_minus, 24.0);
  EXPECT_DOUBLE_EQ(r.w_plus, 120.0 - 24.0);
  EXPECT_NEAR(r.p_two_sided, 0.041259765625, 1e-12);
  EXPECT_NEAR(r.sign_test_p, 2.0 * (1 + 15 + 105) / 32768.0, 1e-12);
}

TEST(WilcoxonSignedRank, EqualsBruteForceEnumerationWithTiesAndZeros) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> u(-4, 4);  // small integers: many ties and zeros
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 3 + trial % 12;
    const auto size = static_cast<std::size_t>(n);
    std::vector<double> a(size), b(size, 0.0), d(size);
    for (int i = 0; i < n; ++i) d[std::size_t(i)] = a[std::size_t(i)] = u(rng);
    const SignedRankResult r = wilcoxon_signed_rank(a, b);
    EXPECT_NEAR(r.p_two_sided, brute_force_p(d), 1e-12) << "trial " << trial;
  }
}

TEST(WilcoxonSignedRank, IsSymmetricAndOneWhenNothingDiffers) {
  const std::vector<double> a{0.01, 0.03, 0.02, 0.05, 0.04};
  const std::vector<double> b{0.02, 0.01, 0.04, 0.01, 0.09};
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank(a, b).p_two_sided, wilcoxon_signed_rank(b, a).p_two_sided);
  const SignedRankResult same = wilcoxon_signed_rank(a, a);
  EXPECT_EQ(same.n, 0);
  EXPECT_DOUBLE_EQ(same.p_two_sided, 1.0);
}

TEST(WilcoxonSignedRank, TwentyPairsAllOneWayAreSignificant) {
  std::vector<double> a(20), b(20);
  for (int i = 0; i < 20; ++i) {
    a[std::size_t(i)] = 0.01 * i;
    b[std::size_t(i)] = 0.01 * i + 0.001 * (i + 1);
  }
  const SignedRankResult r = wilcoxon_signed_rank(a, b);
  EXPECT_NEAR(r.p_two_sided, 2.0 / double(1 << 20), 1e-15);  // only the all-negative assignment
}

TEST(WilcoxonSignedRank, RejectsMismatchedOrNonFiniteSamples) {
  const std::vector<double> a{1.0, 2.0}, b{1.0};
  EXPECT_THROW((void)wilcoxon_signed_rank(a, b), std::invalid_argument);
  const std::vector<double> c{1.0, NAN};
  EXPECT_THROW((void)wilcoxon_signed_rank(a, c), std::invalid_argument);
}

TEST(PairedComparison, TableRowHoldsMeansFailuresAndTheTest) {
  PlannerRuns active{
      "active", {0.01, 0.02, 0.01}, {false, false, true}, {1, 1, 1}, {2, 2, 2}, {5, 5, 5}};
  PlannerRuns random{
      "random", {0.03, 0.02, 0.05}, {true, false, true}, {1, 1, 1}, {2, 2, 2}, {0, 0, 0}};
  const PairedComparison c = compare_paired(active, random);
  EXPECT_EQ(c.runs, 3);
  EXPECT_NEAR(c.mean_a, 0.04 / 3, 1e-12);
  EXPECT_NEAR(c.ratio, (0.04 / 3) / (0.10 / 3), 1e-12);
  EXPECT_EQ(c.failed_a, 1);
  EXPECT_EQ(c.failed_b, 2);
  EXPECT_EQ(c.test.n, 2);  // the equal pair is dropped
  const std::string md = comparison_markdown("hard, free", active, random);
  EXPECT_NE(md.find("| active | 3 | 0.0133 ± 0.0058 | 1/3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| random | 3 |"), std::string::npos);
  random.ate_m.pop_back();
  EXPECT_THROW((void)compare_paired(active, random), std::invalid_argument);
}

}  // namespace
}  // namespace slamadapt::runtime
