#include "slamadapt/profiles/pareto.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

namespace slamadapt::profiles {

bool dominates(std::span<const double> a, std::span<const double> b) {
  assert(a.size() == b.size());
  bool strictly_better = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] > b[i]) return false;
    if (a[i] < b[i]) strictly_better = true;
  }
  return strictly_better;
}

std::vector<std::size_t> non_dominated(const std::vector<ObjectivePoint>& points) {
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < points.size(); ++i) {
    bool dominated = false;
    for (std::size_t j = 0; j < points.size() && !dominated; ++j) {
      dominated = j != i && dominates(points[j], points[i]);
    }
    if (!dominated) front.push_back(i);
  }
  return front;
}

namespace detail {

// Hypervolume of `points` (each strictly inside the reference box) using the first `d` coordinates.
double hv_recursive(std::vector<const double*> points, std::size_t d, const double* reference) {
  if (points.empty()) return 0.0;
  if (d == 1) {
    double best = reference[0];
    for (const double* p : points) best = std::min(best, p[0]);
    return reference[0] - best;
  }
  std::sort(points.begin(), points.end(),
            [d](const double* a, const double* b) { return a[d - 1] < b[d - 1]; });
  if (d == 2) {
    // Sweep in increasing y: each point adds the strip between its x and the best x so far.
    double volume = 0.0;
    double best_x = reference[0];
    for (std::size_t k = 0; k < points.size(); ++k) {
      best_x = std::min(best_x, points[k][0]);
      const double next_y = k + 1 < points.size() ? points[k + 1][1] : reference[1];
      volume += (reference[0] - best_x) * (next_y - points[k][1]);
    }
    return volume;
  }
  double volume = 0.0;
  std::vector<const double*> slice;
  slice.reserve(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    slice.push_back(points[k]);
    const double next_z = k + 1 < points.size() ? points[k + 1][d - 1] : reference[d - 1];
    const double height = next_z - points[k][d - 1];
    if (height <= 0.0) continue;  // same last coordinate as the next point: counted with it
    // Keep only the slice's (d-1)-dim non-dominated points: the recursion is then much smaller.
    std::vector<const double*> reduced;
    for (const double* p : slice) {
      bool dominated = false;
      for (const double* q : slice) {
        if (q == p) continue;
        bool no_worse = true;
        bool better = false;
        for (std::size_t i = 0; i + 1 < d; ++i) {
          if (q[i] > p[i]) no_worse = false;
          if (q[i] < p[i]) better = true;
        }
        if (no_worse && better) {
          dominated = true;
          break;
        }
      }
      if (!dominated) reduced.push_back(p);
    }
    volume += hv_recursive(std::move(reduced), d - 1, reference) * height;
  }
  return volume;
}

}  // namespace detail

double hypervolume(const std::vector<ObjectivePoint>& points, std::span<const double> reference) {
  std::vector<const double*> inside;
  for (const ObjectivePoint& p : points) {
    assert(p.size() == reference.size());
    bool in_box = true;
    for (std::size_t i = 0; i < p.size(); ++i) {
      assert(std::isfinite(p[i]));
      if (!(p[i] < reference[i])) in_box = false;
    }
    if (in_box) inside.push_back(p.data());
  }
  if (reference.empty()) return 0.0;
  return detail::hv_recursive(std::move(inside), reference.size(), reference.data());
}

}  // namespace slamadapt::profiles
