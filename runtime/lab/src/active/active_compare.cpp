// The paired comparison of active_compare.hpp.
#include "slamadapt/runtime/lab/active_compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

namespace slamadapt::runtime {
namespace {

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;
};

MeanStd mean_std(const std::vector<double>& v) {
  MeanStd m;
  if (v.empty()) return m;
  m.mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  double var = 0.0;
  for (double x : v) var += (x - m.mean) * (x - m.mean);
  m.std = v.size() > 1 ? std::sqrt(var / double(v.size() - 1)) : 0.0;
  return m;
}

/// Two-sided exact binomial p of k successes out of n at p = 1/2.
double sign_test(int k, int n) {
  if (n == 0) return 1.0;
  const int tail = std::min(k, n - k);
  double p = 0.0;
  for (int i = 0; i <= tail; ++i) {
    p += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) -
                  n * std::log(2.0));
  }
  return std::min(1.0, 2.0 * p);
}

}  // namespace

SignedRankResult wilcoxon_signed_rank(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size())
    throw std::invalid_argument("wilcoxon_signed_rank: the samples differ in size (" +
                                std::to_string(a.size()) + " vs " + std::to_string(b.size()) + ")");
  std::vector<double> d;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i]))
      throw std::invalid_argument("wilcoxon_signed_rank: pair " + std::to_string(i) +
                                  " is not finite");
    if (a[i] != b[i]) d.push_back(a[i] - b[i]);
  }
  SignedRankResult r;
  r.n = int(d.size());
  if (r.n == 0) return r;
  std::vector<std::size_t> order(d.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return std::abs(d[x]) < std::abs(d[y]);
  });
  // Doubled mid-ranks: a tie group over sorted positions i..j-1 (ranks i+1..j) gets i + j + 1.
  std::vector<int> rank2(d.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && std::abs(d[order[j]]) == std::abs(d[order[i]])) ++j;
    for (std::size_t k = i; k < j; ++k) rank2[order[k]] = int(i + j + 1);
    i = j;
  }
  int w2 = 0;  // doubled W+
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i] > 0.0) {
      w2 += rank2[i];
      ++r.positive;
    }
  }
  const int total2 = std::accumulate(rank2.begin(), rank2.end(), 0);
  r.w_plus = w2 / 2.0;
  r.w_minus = (total2 - w2) / 2.0;
  // count[s] = number of sign assignments whose doubled W+ is s (as probabilities, to stay finite).
  std::vector<double> count(std::size_t(total2) + 1, 0.0);
  count[0] = 1.0;
  int reach = 0;
  for (int rk : rank2) {
    for (int s = reach; s >= 0; --s) count[std::size_t(s + rk)] += count[std::size_t(s)];
    reach += rk;
    for (int s = 0; s <= reach; ++s) count[std::size_t(s)] *= 0.5;
  }
  double lower = 0.0, upper = 0.0;
  for (int s = 0; s <= total2; ++s) {
    if (s <= w2) lower += count[std::size_t(s)];
    if (s >= w2) upper += count[std::size_t(s)];
  }
  r.p_two_sided = std::min(1.0, 2.0 * std::min(lower, upper));
  r.sign_test_p = sign_test(r.positive, r.n);
  return r;
}

PairedComparison compare_paired(const PlannerRuns& a, const PlannerRuns& b) {
  if (a.ate_m.size() != b.ate_m.size() || a.failed.size() != a.ate_m.size() ||
      b.failed.size() != b.ate_m.size())
    throw std::invalid_argument("compare_paired: '" + a.name + "' and '" + b.name +
                                "' need the same number of runs (same seeds)");
  PairedComparison c;
  c.runs = int(a.ate_m.size());
  const MeanStd ma = mean_std(a.ate_m), mb = mean_std(b.ate_m);
  c.mean_a = ma.mean;
  c.std_a = ma.std;
  c.mean_b = mb.mean;
  c.std_b = mb.std;
  c.ratio = mb.mean > 0.0 ? ma.mean / mb.mean : 0.0;
  c.failed_a = int(std::count(a.failed.begin(), a.failed.end(), true));
  c.failed_b = int(std::count(b.failed.begin(), b.failed.end(), true));
  c.test = wilcoxon_signed_rank(a.ate_m, b.ate_m);
  return c;
}

std::string comparison_markdown(const std::string& title,
                                const PlannerRuns& a,
                                const PlannerRuns& b) {
  const PairedComparison c = compare_paired(a, b);
  std::string out;
  char line[512];
  out.append("### ").append(title).append("\n\n");
  out.append("| planner | runs | ATE m (mean ± std) | failed | path m | rot deg | plan ms |\n");
  out.append("|---|---|---|---|---|---|---|\n");
  for (const PlannerRuns* p : {&a, &b}) {
    const MeanStd ate = mean_std(p->ate_m);
    const int failed = int(std::count(p->failed.begin(), p->failed.end(), true));
    std::snprintf(line,
                  sizeof(line),
                  "| %s | %zu | %.4f ± %.4f | %d/%zu | %.2f | %.0f | %.1f |\n",
                  p->name.c_str(),
                  p->ate_m.size(),
                  ate.mean,
                  ate.std,
                  failed,
                  p->ate_m.size(),
                  mean_std(p->path_m).mean,
                  mean_std(p->rotation_deg).mean,
                  mean_std(p->plan_ms).mean);
    out.append(line);
  }
  std::snprintf(line,
                sizeof(line),
                "\n%s / %s mean ATE: %.2f; Wilcoxon signed-rank (paired, %d non-zero pairs): W+ = "
                "%.1f, W- = %.1f, p = %.4g; %s lower in %d of %d; sign test p = %.4g\n",
                a.name.c_str(),
                b.name.c_str(),
                c.ratio,
                c.test.n,
                c.test.w_plus,
                c.test.w_minus,
                c.test.p_two_sided,
                a.name.c_str(),
                c.test.n - c.test.positive,
                c.test.n,
                c.test.sign_test_p);
  out.append(line);
  return out;
}

}  // namespace slamadapt::runtime
