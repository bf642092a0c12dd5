// Internal: smoothed distributions and their KL divergence, shared by the histogram measures of
// the engine (intensity_histograms.cpp, depth_normals.cpp) and its dispatch (divergence.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace slamadapt::runtime::detail {

inline constexpr int kGreyLevels = 256;

/// Builds a smoothed distribution from raw counts: p = (h + s)/(n + B s); returns sum p log p.
template <typename Count>
inline void fill_distribution(const Count* h,
                              int bins,
                              double s,
                              std::vector<double>& p,
                              std::vector<double>& log_p,
                              double& neg_entropy) {
  double total = 0.0;
  for (int u = 0; u < bins; ++u) total += double(h[u]);
  const double inv = 1.0 / (total + bins * s);
  double ne = 0.0;
  for (int u = 0; u < bins; ++u) {
    p[size_t(u)] = (double(h[u]) + s) * inv;
    log_p[size_t(u)] = std::log(p[size_t(u)]);
    ne += p[size_t(u)] * log_p[size_t(u)];
  }
  neg_entropy = ne;
}

/// KL(c || r) = sum p_c log p_c - sum p_c log p_r, clamped at 0 against rounding.
inline double kl(const std::vector<double>& p_c,
                 double neg_entropy_c,
                 const std::vector<double>& log_p_r) {
  double cross = 0.0;
  const size_t n = p_c.size();
  for (size_t u = 0; u < n; ++u) cross += p_c[u] * log_p_r[u];
  return std::max(0.0, neg_entropy_c - cross);
}

}  // namespace slamadapt::runtime::detail
