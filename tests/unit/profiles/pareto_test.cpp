// Pareto dominance, fronts and exact hypervolume against brute-force oracles.
#include <gtest/gtest.h>

#include <random>

#include "slamadapt/profiles/pareto.hpp"

namespace slamadapt::profiles {
namespace {

std::vector<ObjectivePoint> random_integer_points(std::mt19937& rng, int n, int d, int range) {
  std::uniform_int_distribution<int> coord(0, range - 1);
  std::vector<ObjectivePoint> points(n, ObjectivePoint(d));
  for (auto& p : points) {
    for (double& x : p) x = coord(rng);
  }
  return points;
}

// Exact for integer coordinates: counts the unit cells [c, c+1)^d inside [0, r)^d that some
// point dominates (p <= c in every coordinate).
double grid_hypervolume(const std::vector<ObjectivePoint>& points, int d, int r) {
  std::vector<int> cell(d, 0);
  long count = 0;
  while (true) {
    for (const auto& p : points) {
      bool covered = true;
      for (int i = 0; i < d; ++i) covered = covered && p[i] <= cell[i];
      if (covered) {
        ++count;
        break;
      }
    }
    int i = 0;
    while (i < d && ++cell[i] == r) cell[i++] = 0;
    if (i == d) break;
  }
  return static_cast<double>(count);
}

TEST(Pareto, DominatesNeedsNoWorseEverywhereAndBetterSomewhere) {
  const std::vector<double> a{1, 2}, b{2, 2}, c{1, 2}, d{0, 3};
  EXPECT_TRUE(dominates(a, b));
  EXPECT_FALSE(dominates(b, a));
  EXPECT_FALSE(dominates(a, c));  // equal points do not dominate each other
  EXPECT_FALSE(dominates(a, d));
  EXPECT_FALSE(dominates(d, a));
}

TEST(Pareto, FrontHoldsExactlyTheUndominatedPoints) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const auto points = random_integer_points(rng, 40, 3, 10);
    const auto front = non_dominated(points);
    std::vector<bool> in_front(points.size(), false);
    for (auto i : front) in_front[i] = true;
    for (std::size_t i = 0; i < points.size(); ++i) {
      bool dominated = false;
      for (std::size_t j = 0; j < points.size(); ++j) dominated |= dominates(points[j], points[i]);
      EXPECT_EQ(in_front[i], !dominated) << "point " << i;
    }
  }
}

TEST(Pareto, HypervolumeOfTwoPointsIn2d) {
  const std::vector<ObjectivePoint> points{{1, 2}, {2, 1}};
  const std::vector<double> ref{3, 3};
  EXPECT_DOUBLE_EQ(hypervolume(points, ref), 3.0);
}

TEST(Pareto, PointsOutsideTheReferenceBoxAddNothing) {
  const std::vector<double> ref{3, 3};
  EXPECT_DOUBLE_EQ(hypervolume({{1, 2}, {4, 0}, {0, 3}}, ref), 2.0);
  EXPECT_DOUBLE_EQ(hypervolume({}, ref), 0.0);
}

class HypervolumeOracle : public ::testing::TestWithParam<int> {};

TEST_P(HypervolumeOracle, MatchesGridCountOnRandomIntegerPoints) {
  const int d = GetParam();
  const int r = d == 4 ? 6 : 9;
  std::mt19937 rng(100 + d);
  const std::vector<double> ref(d, r);
  for (int trial = 0; trial < 15; ++trial) {
    const auto points = random_integer_points(rng, 1 + trial, d, r + 1);  // some beyond the ref
    EXPECT_DOUBLE_EQ(hypervolume(points, ref), grid_hypervolume(points, d, r))
        << "d=" << d << " trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, HypervolumeOracle, ::testing::Values(1, 2, 3, 4));

TEST(Pareto, HypervolumeIgnoresOrderAndDominatedPoints) {
  std::mt19937 rng(3);
  auto points = random_integer_points(rng, 25, 3, 10);
  const std::vector<double> ref{10, 10, 10};
  const double hv = hypervolume(points, ref);
  std::shuffle(points.begin(), points.end(), rng);
  EXPECT_DOUBLE_EQ(hypervolume(points, ref), hv);
  std::vector<ObjectivePoint> front;
  for (auto i : non_dominated(points)) front.push_back(points[i]);
  EXPECT_DOUBLE_EQ(hypervolume(front, ref), hv);
}

}  // namespace
}  // namespace slamadapt::profiles
