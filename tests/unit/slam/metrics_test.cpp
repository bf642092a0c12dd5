// Trajectory metrics on synthetic trajectories with known answers, association against a
// brute-force transcription of associate.py, and TUM file reading/writing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <tuple>
#include <vector>

#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A smooth 3D motion: a loop with changing orientation, 30 Hz stamps.
Trajectory make_trajectory(std::size_t n, double t0 = 100.0) {
  Trajectory trajectory;
  for (std::size_t k = 0; k < n; ++k) {
    const double s = double(k) / 30.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(std::cos(s), std::sin(1.3 * s), 0.2 * s);
    T.linear() = (Eigen::AngleAxisd(0.5 * s, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.2 * std::sin(s), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    trajectory.push_back(StampedPose::from_isometry(t0 + s, T));
  }
  return trajectory;
}

Trajectory transformed(const Trajectory& trajectory, const Eigen::Isometry3d& T_new_old) {
  Trajectory out;
  for (const StampedPose& p : trajectory) {
    out.push_back(StampedPose::from_isometry(p.t_s, T_new_old * p.T_world_cam()));
  }
  return out;
}

Eigen::Isometry3d some_rigid_transform() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(2.0, -1.0, 0.5);
  return T;
}

/// associate.py, transcribed literally: all candidates, sort (diff, a, b), greedy.
std::vector<std::pair<double, double>> associate_brute_force(const std::vector<double>& first,
                                                             const std::vector<double>& second,
                                                             double max_difference) {
  std::vector<double> a_keys = first;
  std::vector<double> b_keys = second;
  std::vector<std::tuple<double, double, double>> potential;
  for (const double a : a_keys) {
    for (const double b : b_keys) {
      if (std::abs(a - b) < max_difference) potential.emplace_back(std::abs(a - b), a, b);
    }
  }
  std::sort(potential.begin(), potential.end());
  std::vector<std::pair<double, double>> matches;
  for (const auto& [diff, a, b] : potential) {
    const auto ia = std::find(a_keys.begin(), a_keys.end(), a);
    const auto ib = std::find(b_keys.begin(), b_keys.end(), b);
    if (ia != a_keys.end() && ib != b_keys.end()) {
      a_keys.erase(ia);
      b_keys.erase(ib);
      matches.emplace_back(a, b);
    }
  }
  std::sort(matches.begin(), matches.end());
  return matches;
}

TEST(Associate, MatchesBruteForceAssociatePyOnJitteredStamps) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.015, 0.015);
  std::bernoulli_distribution drop(0.2);
  for (int trial = 0; trial < 20; ++trial) {
    Trajectory first;
    Trajectory second;
    for (int k = 0; k < 150; ++k) {
      // 100 Hz first list, ~30 Hz second list with jitter and gaps: many competing candidates.
      StampedPose p;
      p.t_s = 10.0 + 0.01 * k;
      first.push_back(p);
      if (k % 3 == 0 && !drop(rng)) {
        p.t_s = 10.0 + 0.01 * k + jitter(rng);
        second.push_back(p);
      }
    }
    std::vector<double> a;
    std::vector<double> b;
    for (const auto& p : first) a.push_back(p.t_s);
    for (const auto& p : second) b.push_back(p.t_s);
    const auto expected = associate_brute_force(a, b, 0.02);
    const auto got = associate(first, second);
    ASSERT_EQ(got.size(), expected.size()) << "trial " << trial;
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(first[got[k].first].t_s, expected[k].first);
      EXPECT_EQ(second[got[k].second].t_s, expected[k].second);
    }
  }
}

TEST(Associate, UsesEachStampOnceAndOnlyWithinMaxDifference) {
  Trajectory first(3);
  Trajectory second(2);
  first[0].t_s = 1.000;
  first[1].t_s = 1.010;
  first[2].t_s = 1.100;
  second[0].t_s = 1.005;  // equally close to 1.000 and 1.010: tie broken by the smaller stamp
  second[1].t_s = 1.125;  // 0.025 from 1.100: too far
  const auto matches = associate(first, second);
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].first, 0u);
  EXPECT_EQ(matches[0].second, 0u);
}

TEST(Associate, RejectsNonPositiveMaxDifference) {
  AssociationOptions options;
  options.max_difference_s = 0.0;
  EXPECT_THROW(options.validate(), MetricsError);
}

TEST(Ate, IsZeroForARigidlyTransformedCopy) {
  const Trajectory gt = make_trajectory(200);
  const Trajectory est = transformed(gt, some_rigid_transform());
  const AteResult ate = compute_ate(gt, est);
  EXPECT_EQ(ate.translation_m.count, 200u);
  EXPECT_LT(ate.translation_m.rmse, 1e-9);
  EXPECT_LT(ate.translation_m.max, 1e-9);
  // The alignment found is the inverse of the transform applied.
  EXPECT_TRUE(ate.T_gt_est.isApprox(some_rigid_transform().inverse(), 1e-9));
}

TEST(Ate, ReportsTheNoiseAddedToPositions) {
  const Trajectory gt = make_trajectory(3000);
  Trajectory est = transformed(gt, some_rigid_transform());
  std::mt19937 rng(42);
  const double sigma_m = 0.01;
  std::normal_distribution<double> noise(0.0, sigma_m);
  for (StampedPose& p : est) p.t_world_cam += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const AteResult ate = compute_ate(gt, est);
  // E|e|^2 = 3 sigma^2 for isotropic noise (the 6-DoF alignment absorbs a negligible part).
  EXPECT_NEAR(ate.translation_m.rmse, std::sqrt(3.0) * sigma_m, 0.05 * std::sqrt(3.0) * sigma_m);
  EXPECT_LT(ate.translation_m.mean, ate.translation_m.rmse);
  EXPECT_LE(ate.translation_m.min, ate.translation_m.median);
  EXPECT_LE(ate.translation_m.median, ate.translation_m.max);
}

TEST(Ate, AlignmentIsARotationNotAReflection) {
  // A mirrored (non-planar) trajectory fits exactly with a reflection; the S fix must refuse it.
  const Trajectory gt = make_trajectory(100);
  Trajectory est = gt;
  for (StampedPose& p : est) p.t_world_cam.x() = -p.t_world_cam.x();
  const AteResult ate = compute_ate(gt, est);
  EXPECT_NEAR(ate.T_gt_est.linear().determinant(), 1.0, 1e-9);
  EXPECT_GT(ate.translation_m.rmse, 0.01);
}

TEST(Ate, ThrowsWhenTimestampsDoNotOverlap) {
  const Trajectory gt = make_trajectory(50, 0.0);
  const Trajectory est = make_trajectory(50, 1000.0);
  EXPECT_THROW((void)compute_ate(gt, est), MetricsError);
}

TEST(Rpe, IsZeroForARigidlyTransformedCopy) {
  const Trajectory gt = make_trajectory(100);
  const Trajectory est = transformed(gt, some_rigid_transform());
  const RpeResult rpe = compute_rpe(gt, est);
  EXPECT_LT(rpe.translation_m.max, 1e-9);
  EXPECT_LT(rpe.rotation_deg.max, 1e-4);
}

TEST(Rpe, MeasuresAKnownPerFrameDrift) {
  // Ground truth moves 0.10 m and turns 2 deg per frame; the estimate 0.11 m and 3 deg.
  Trajectory gt;
  Trajectory est;
  Eigen::Isometry3d T_gt = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_est = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 50; ++k) {
    gt.push_back(StampedPose::from_isometry(k / 30.0, T_gt));
    est.push_back(StampedPose::from_isometry(k / 30.0, T_est));
    Eigen::Isometry3d step_gt = Eigen::Isometry3d::Identity();
    step_gt.translation() = Eigen::Vector3d(0.10, 0.0, 0.0);
    step_gt.linear() = Eigen::AngleAxisd(2.0 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d step_est = Eigen::Isometry3d::Identity();
    step_est.translation() = Eigen::Vector3d(0.11, 0.0, 0.0);
    step_est.linear() = Eigen::AngleAxisd(3.0 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_gt = T_gt * step_gt;
    T_est = T_est * step_est;
  }
  const RpeResult rpe = compute_rpe(gt, est);
  // E = (est_1^-1 est_0)^-1 (gt_1^-1 gt_0) = step_est * step_gt^-1: rotation 1 deg, and
  // translation t_est - R(1 deg) t_gt, of length |(0.11, 0) - 0.10 (cos 1deg, sin 1deg)|.
  const double expected_m =
      std::hypot(0.11 - 0.10 * std::cos(1.0 * kDeg), 0.10 * std::sin(1.0 * kDeg));
  // TUM drops pairs whose second pose is the last one: 50 poses, delta 1 -> 48 pairs.
  EXPECT_EQ(rpe.translation_m.count, 48u);
  EXPECT_NEAR(rpe.translation_m.rmse, expected_m, 1e-9);
  EXPECT_NEAR(rpe.translation_m.std, 0.0, 1e-9);
  EXPECT_NEAR(rpe.rotation_deg.mean, 1.0, 1e-6);

  RpeOptions options;
  options.delta_frames = 5;
  EXPECT_EQ(compute_rpe(gt, est, options).translation_m.count, 50u - 1u - 5u);
}

TEST(Rpe, SkipsPosesWithoutOrientationLikeTumsReader) {
  Trajectory gt = make_trajectory(60);
  Trajectory est = transformed(gt, some_rigid_transform());
  est[10].q_world_cam.coeffs().setZero();
  const RpeResult rpe = compute_rpe(gt, est);
  EXPECT_EQ(rpe.translation_m.count, 59u - 2u);
  for (const RpePair& pair : rpe.pairs) EXPECT_NE(pair.t_est_0_s, est[10].t_s);
}

TEST(Rpe, RejectsDeltaBelowOne) {
  RpeOptions options;
  options.delta_frames = 0;
  EXPECT_THROW(options.validate(), MetricsError);
}

TEST(ErrorStats, MatchesNumpyConventions) {
  const ErrorStats s = error_stats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);              // mean of the two middle values
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));      // population std
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_EQ(error_stats({}).count, 0u);
}

TEST(FrameTimeStats, SummarisesTimesPerFrame) {
  std::vector<double> times(100);
  for (int k = 0; k < 100; ++k) times[std::size_t(k)] = double(k + 1);  // 1..100 ms
  const FrameTimeStats s = frame_time_stats(times);
  EXPECT_EQ(s.frames, 100u);
  EXPECT_DOUBLE_EQ(s.mean_ms, 50.5);
  EXPECT_DOUBLE_EQ(s.median_ms, 50.5);
  EXPECT_DOUBLE_EQ(s.p95_ms, 95.0);
  EXPECT_DOUBLE_EQ(s.max_ms, 100.0);
  EXPECT_NEAR(s.fps, 1000.0 * 100.0 / 5050.0, 1e-12);
  EXPECT_EQ(frame_time_stats({}).fps, 0.0);
}

TEST(PeakMemory, GrowsWhenTheProcessTouchesMoreMemory) {
  const std::int64_t before = peak_memory_bytes();
  ASSERT_GT(before, 0);
  std::vector<char> block(std::size_t(64) << 20, 1);  // 64 MiB, touched
  const std::int64_t current = current_memory_bytes();
  const std::int64_t after = peak_memory_bytes();  // read second: the peak is at least `current`
  EXPECT_GE(after, before);
  EXPECT_GE(after, std::int64_t(block.size()));
  EXPECT_GE(after, current);
}

TEST(TumTrajectory, ReadsCommentsCommasAndTabs) {
  std::istringstream in(
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1.5 1 2 3 0 0 0 1\n"
      "1.6,1,2,3,0,0,0.7071068,0.7071068\r\n"
      "1.7\t+1\t2\t3\t0\t0\t0\t1\n");
  const Trajectory t = parse_tum_trajectory(in, "mem");
  ASSERT_EQ(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t[1].t_s, 1.6);
  EXPECT_DOUBLE_EQ(t[1].q_world_cam.w(), 0.7071068);
  EXPECT_DOUBLE_EQ(t[2].t_world_cam.x(), 1.0);
}

std::string parse_error(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)parse_tum_trajectory(in, "est.txt");
  } catch (const TrajectoryError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TumTrajectory, NamesFileLineAndFieldOfAMalformedLine) {
  EXPECT_EQ(parse_error("# c\n1 2 3 4 0 0 0 1\n1 2 3\n"),
            "est.txt:3: expected 8 fields 'timestamp tx ty tz qx qy qz qw', got 3");
  EXPECT_EQ(parse_error("1 2 3 4 0 x 0 1\n"), "est.txt:1: field 6 (qy) 'x' is not a number");
  EXPECT_EQ(parse_error("1 2 nan 4 0 0 0 1\n"), "est.txt:1: field 3 (ty) is not finite");
  EXPECT_EQ(parse_error("1 2 3 4 0 0 0 1 9\n"),
            "est.txt:1: more than 8 fields; expected 'timestamp tx ty tz qx qy qz qw'");
  EXPECT_THROW((void)read_tum_trajectory("/nonexistent/traj.txt"), TrajectoryError);
}

TEST(TumTrajectory, WritesWhatItReads) {
  const Trajectory original = make_trajectory(20);
  const auto path = test::scratch_dir("write") / "traj.txt";
  write_tum_trajectory(path.string(), original, "test");
  const Trajectory again = read_tum_trajectory(path.string());
  ASSERT_EQ(again.size(), original.size());
  for (std::size_t k = 0; k < again.size(); ++k) {
    EXPECT_NEAR(again[k].t_s, original[k].t_s, 1e-6);
    EXPECT_TRUE(again[k].T_world_cam().isApprox(original[k].T_world_cam(), 1e-7));
  }
}

TEST(TumTrajectory, WritesOneLinePerPoseEvenForHugeStamps) {
  // "%.6f" of 1e300 has 301 digits: a fixed 256-byte line buffer merged this pose with the next
  // (found by fuzz_trajectory; corpus/trajectory/huge_values.txt).
  Trajectory poses(2);
  poses[0].t_s = 1e300;
  poses[0].t_world_cam = {1e300, -1e300, 1.0};
  poses[1].t_s = -1.7e308;
  std::ostringstream out;
  write_tum_trajectory(out, poses);
  std::istringstream in(out.str());
  const Trajectory again = parse_tum_trajectory(in, "written");
  ASSERT_EQ(again.size(), 2u);
  EXPECT_EQ(again[0].t_s, 1e300);
  EXPECT_EQ(again[0].t_world_cam.x(), 1e300);
  EXPECT_EQ(again[1].t_s, -1.7e308);
}

}  // namespace
}  // namespace slamadapt::slam
