// RER / RCM on sampled synthetic surfaces (plane, sphere) with known perturbations, against a
// brute-force nearest-distance oracle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "slamadapt/slam/map_metrics.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

PointCloud sample_sphere(std::size_t n, float radius, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  PointCloud out;
  while (out.size() < n) {
    const Eigen::Vector3f d(g(rng), g(rng), g(rng));
    if (d.norm() > 1e-3f) out.push_back(radius * d.normalized() + Eigen::Vector3f(0.2f, -0.1f, 2.0f));
  }
  return out;
}

/// A wavy plane (so that ICP is constrained in-plane too) sampled on a grid, `step` m apart.
PointCloud sample_wavy_plane(float size, float step) {
  PointCloud out;
  for (float x = -size / 2; x <= size / 2; x += step) {
    for (float y = -size / 2; y <= size / 2; y += step) {
      out.emplace_back(x, y, 0.05f * std::sin(6.0f * x) * std::cos(5.0f * y));
    }
  }
  return out;
}

double brute_force_mean_distance(const PointCloud& from, const PointCloud& to) {
  double sum = 0.0;
  for (const auto& p : from) {
    double best = 1e30;
    for (const auto& q : to) best = std::min(best, double((p - q).norm()));
    sum += best;
  }
  return sum / double(from.size());
}

Eigen::Isometry3f small_offset() {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(0.03f, Eigen::Vector3f(0.2f, 1.0f, 0.3f).normalized())
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3f(0.015f, -0.01f, 0.01f);
  return T;
}

TEST(Rer, IsZeroForTheSurfaceItself) {
  const PointCloud gt = sample_sphere(3000, 0.5f, 1);
  const RerResult rer = compute_rer(gt, gt);
  EXPECT_EQ(rer.points, gt.size());
  EXPECT_LT(rer.max_m, 1e-6);
}

TEST(Rer, IcpRemovesARigidOffset) {
  const PointCloud gt = sample_wavy_plane(1.0f, 0.01f);
  PointCloud map;
  for (std::size_t k = 0; k < gt.size(); k += 3) map.push_back(small_offset() * gt[k]);

  RerOptions raw;
  raw.align_with_icp = false;
  const RerResult before = compute_rer(map, gt, raw);
  EXPECT_NEAR(before.mean_m, brute_force_mean_distance(map, gt), 1e-6);
  EXPECT_GT(before.mean_m, 0.005);

  const RerResult after = compute_rer(map, gt);
  EXPECT_TRUE(after.icp_converged);
  EXPECT_LT(after.mean_m, 0.002);
  EXPECT_LT(after.mean_m, 0.2 * before.mean_m);
  // The alignment found turns the map back by (about) the 1.7 deg it was turned.
  const Eigen::AngleAxisd turn(after.T_gt_map.linear());
  EXPECT_NEAR(turn.angle(), 0.03, 0.01);
}

TEST(Rer, MeasuresSurfaceNoise) {
  // Radial noise on a densely sampled sphere: the distance to the surface is |noise|, whose mean is
  // sigma * sqrt(2 / pi) for a normal distribution (plus a little sampling gap of the ground truth).
  const PointCloud gt = sample_sphere(40000, 0.5f, 2);
  const float sigma = 0.004f;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, sigma);
  PointCloud map;
  const Eigen::Vector3f centre(0.2f, -0.1f, 2.0f);
  for (std::size_t k = 0; k < gt.size(); k += 20) {
    const Eigen::Vector3f radial = (gt[k] - centre).normalized();
    map.push_back(gt[k] + noise(rng) * radial);
  }
  RerOptions options;
  options.align_with_icp = false;
  const RerResult rer = compute_rer(map, gt, options);
  EXPECT_NEAR(rer.mean_m, sigma * std::sqrt(2.0 / std::numbers::pi), 0.25 * sigma);
  EXPECT_NEAR(rer.rmse_m, sigma, 0.25 * sigma);
  EXPECT_LE(rer.median_m, rer.max_m);
}

TEST(Rcm, CountsTheCoveredPartOfTheSurface) {
  const PointCloud gt = sample_sphere(4000, 0.5f, 4);
  PointCloud half;
  for (const auto& p : gt) {
    if (p.z() < 2.0f) half.push_back(p);  // the half facing the camera
  }
  const RcmResult full = compute_rcm(gt, gt);
  EXPECT_EQ(full.covered, gt.size());
  EXPECT_DOUBLE_EQ(full.completeness, 1.0);
  const RcmResult rcm = compute_rcm(half, gt);
  EXPECT_NEAR(rcm.completeness, 0.5, 0.05);
  EXPECT_EQ(rcm.gt_points, gt.size());

  // Moved 5 cm away, nothing is within 2 cm; moved back by the transform, everything is.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  PointCloud shifted;
  for (const auto& p : gt) shifted.push_back(p + Eigen::Vector3f(0.0f, 0.0f, -1.0f));
  EXPECT_LT(compute_rcm(shifted, gt).completeness, 0.01);
  EXPECT_DOUBLE_EQ(compute_rcm(shifted, gt, {}, T).completeness, 1.0);
}

TEST(MapMetrics, ReadsAndWritesPlyFiles) {
  const PointCloud gt = sample_wavy_plane(0.6f, 0.01f);
  PointCloud map;
  for (std::size_t k = 0; k < gt.size(); k += 2) map.push_back(small_offset() * gt[k]);
  const auto dir = test::scratch_dir("ply");
  write_ply_points((dir / "gt.ply").string(), gt);
  write_ply_points((dir / "map.ply").string(), map);
  const PointCloud again = read_ply_points((dir / "gt.ply").string());
  ASSERT_EQ(again.size(), gt.size());
  EXPECT_TRUE(again.front().isApprox(gt.front()));
  const MapMetrics m =
      compute_map_metrics((dir / "map.ply").string(), (dir / "gt.ply").string());
  EXPECT_LT(m.rer.mean_m, 0.003);
  EXPECT_GT(m.rcm.completeness, 0.95);
}

TEST(MapMetrics, RejectsEmptyCloudsAndMissingFiles) {
  EXPECT_THROW((void)compute_rer({}, {Eigen::Vector3f::Zero()}), MapMetricsError);
  EXPECT_THROW((void)compute_rcm({Eigen::Vector3f(NAN, 0, 0)}, {Eigen::Vector3f::Zero()}),
               MapMetricsError);
  EXPECT_THROW((void)read_ply_points("/nonexistent/map.ply"), MapMetricsError);
  RcmOptions bad;
  bad.threshold_m = 0.0;
  EXPECT_THROW(bad.validate(), MapMetricsError);
}

}  // namespace
}  // namespace slamadapt::slam
