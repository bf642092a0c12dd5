// Paired comparison of two planners over the same seeds (docs/active-slam.md's table).
//
// Wilcoxon signed-rank test of paired samples a_i, b_i: the differences d_i = a_i - b_i, zeros
// dropped (Wilcoxon's rule), |d_i| ranked with mid-ranks for ties; W+ = sum of the ranks of the
// positive d_i, W- of the negative. The p-value is exact: the distribution of W+ under H0 (each
// sign + or - with probability 1/2, independently) is counted by dynamic programming over the
// doubled ranks (integers also with mid-ranks), so it is the permutation distribution given the
// observed ranks, ties included, for any n. Two-sided p = min(1, 2 min(P(W+ <= w), P(W+ >= w))).
// The sign test (binomial, p = 1/2) on the same non-zero differences is given beside it.
//
// Pure functions; no I/O.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace slamadapt::runtime {

struct SignedRankResult {
  int n = 0;             ///< pairs with a non-zero difference
  int positive = 0;      ///< of those, a_i > b_i
  double w_plus = 0.0;   ///< sum of ranks of the positive differences
  double w_minus = 0.0;  ///< sum of ranks of the negative differences
  double p_two_sided = 1.0;
  double sign_test_p = 1.0;  ///< two-sided exact binomial p of `positive` out of n
};

/// Throws std::invalid_argument when the spans differ in size or hold a non-finite value.
[[nodiscard]] SignedRankResult wilcoxon_signed_rank(std::span<const double> a,
                                                    std::span<const double> b);

/// One planner's runs over the seeds, in seed order.
struct PlannerRuns {
  std::string name;
  std::vector<double> ate_m;
  std::vector<bool> failed;
  std::vector<double> path_m;
  std::vector<double> rotation_deg;
  std::vector<double> plan_ms;
};

/// The paired table row: "a vs b" over the same seeds (sizes must match; throws otherwise).
struct PairedComparison {
  int runs = 0;
  double mean_a = 0.0, std_a = 0.0, mean_b = 0.0, std_b = 0.0;  ///< ATE, m (sample std)
  double ratio = 0.0;                                           ///< mean_a / mean_b
  int failed_a = 0, failed_b = 0;
  SignedRankResult test;  ///< on the ATE pairs (a - b)
};
[[nodiscard]] PairedComparison compare_paired(const PlannerRuns& a, const PlannerRuns& b);

/// Markdown: a header line, the separator, one line per planner and the test line.
[[nodiscard]] std::string comparison_markdown(const std::string& title,
                                              const PlannerRuns& a,
                                              const PlannerRuns& b);

}  // namespace slamadapt::runtime
