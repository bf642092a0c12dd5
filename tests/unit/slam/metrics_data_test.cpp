// ATE and RPE on the four reference pairs of ../shared/data/trajectories must reproduce the
// figures TUM's evaluate_ate.py / evaluate_rpe.py give (README table there) to 1e-4 m.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <string>
#include <vector>

#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"
#include "test_data.hpp"

namespace slamadapt::slam {
namespace {

struct ReferenceFigures {
  const char* estimate;
  const char* ground_truth;
  std::size_t ate_pairs;
  double ate_rmse_m;
  double ate_mean_m;
  std::size_t rpe_pairs;
  double rpe_trans_rmse_m;
};

// From ../shared/data/README.md (computed there with TUM's own scripts).
constexpr ReferenceFigures kReference[] = {
    {"fr1_xyz.rgbdslam.txt", "fr1_xyz.groundtruth.txt", 786, 0.013473, 0.012029, 783, 0.005763},
    {"fr1_desk.rgbdslam.txt", "fr1_desk.groundtruth.txt", 574, 0.025831, 0.023132, 571, 0.011707},
    {"fr1_rpy.rgbdslam.txt", "fr1_rpy.groundtruth.txt", 683, 0.028738, 0.024571, 681, 0.012148},
    {"fr2_desk.orbslam.txt", "fr2_desk.groundtruth.txt", 2223, 0.008144, 0.007514, 2060, 0.003381},
};

class TumReference : public ::testing::TestWithParam<ReferenceFigures> {
 protected:
  static Trajectory read(const char* name) {
    return read_tum_trajectory((test::data_path("trajectories") / name).string());
  }
};

TEST_P(TumReference, AteAndRpeMatchTumTools) {
  SLAMADAPT_REQUIRE_DATA("trajectories");
  const ReferenceFigures& ref = GetParam();
  const Trajectory gt = read(ref.ground_truth);
  const Trajectory est = read(ref.estimate);

  const AteResult ate = compute_ate(gt, est);
  EXPECT_EQ(ate.translation_m.count, ref.ate_pairs);
  EXPECT_NEAR(ate.translation_m.rmse, ref.ate_rmse_m, 1e-4);
  EXPECT_NEAR(ate.translation_m.mean, ref.ate_mean_m, 1e-4);
  // The table rounds to 1e-6; a faithful implementation lands within that rounding.
  EXPECT_NEAR(ate.translation_m.rmse, ref.ate_rmse_m, 1e-6);
  EXPECT_NEAR(ate.translation_m.mean, ref.ate_mean_m, 1e-6);

  const RpeResult rpe = compute_rpe(gt, est);
  EXPECT_EQ(rpe.translation_m.count, ref.rpe_pairs);
  EXPECT_NEAR(rpe.translation_m.rmse, ref.rpe_trans_rmse_m, 1e-4);
  EXPECT_NEAR(rpe.translation_m.rmse, ref.rpe_trans_rmse_m, 1e-6);
  EXPECT_GT(rpe.rotation_deg.rmse, 0.0);
}

/// The oracle: evaluate_ate.py's align() written out (numpy's SVD of W^T with the reflection fix),
/// the hand-written alignment compute_ate used before Eigen::umeyama.
std::vector<double> svd_aligned_errors(const Trajectory& gt, const Trajectory& est,
                                       const std::vector<Association>& pairs) {
  const auto n = std::ptrdiff_t(pairs.size());
  Eigen::Matrix3Xd model(3, n), data(3, n);
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    model.col(k) = est[pairs[std::size_t(k)].second].t_world_cam;
    data.col(k) = gt[pairs[std::size_t(k)].first].t_world_cam;
  }
  const Eigen::Vector3d model_mean = model.rowwise().mean();
  const Eigen::Vector3d data_mean = data.rowwise().mean();
  const Eigen::Matrix3d W = (model.colwise() - model_mean) * (data.colwise() - data_mean).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(W.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().transpose().determinant() < 0.0) S(2, 2) = -1.0;
  const Eigen::Matrix3d rot = svd.matrixU() * S * svd.matrixV().transpose();
  const Eigen::Vector3d trans = data_mean - rot * model_mean;
  std::vector<double> errors;
  for (std::ptrdiff_t k = 0; k < n; ++k) errors.push_back((rot * model.col(k) + trans - data.col(k)).norm());
  return errors;
}

TEST_P(TumReference, AlignmentMatchesTheClosedFormSvdTo1e9) {
  SLAMADAPT_REQUIRE_DATA("trajectories");
  const ReferenceFigures& ref = GetParam();
  const Trajectory gt = read(ref.ground_truth);
  const Trajectory est = read(ref.estimate);
  const AteResult ate = compute_ate(gt, est);
  const std::vector<double> oracle = svd_aligned_errors(gt, est, ate.associations);
  ASSERT_EQ(ate.errors_m.size(), oracle.size());
  double sum_sq = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < oracle.size(); ++k) {
    worst = std::max(worst, std::abs(ate.errors_m[k] - oracle[k]));
    sum_sq += oracle[k] * oracle[k];
  }
  EXPECT_LT(worst, 1e-9) << "largest per-pose difference, m";
  EXPECT_NEAR(ate.translation_m.rmse, std::sqrt(sum_sq / double(oracle.size())), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(FourPairs, TumReference, ::testing::ValuesIn(kReference),
                         [](const auto& param_info) {
                           std::string name = param_info.param.estimate;
                           name = name.substr(0, name.find('.'));
                           return name;
                         });

TEST(TumReference, AteIsTheSameAfterWritingAndReadingTheEstimate) {
  SLAMADAPT_REQUIRE_DATA("trajectories");
  const auto dir = test::data_path("trajectories");
  const Trajectory gt = read_tum_trajectory((dir / "fr1_xyz.groundtruth.txt").string());
  const Trajectory est = read_tum_trajectory((dir / "fr1_xyz.rgbdslam.txt").string());
  const auto path = test::scratch_dir("roundtrip") / "est.txt";
  write_tum_trajectory(path.string(), est, "written by metrics_data_test");
  const Trajectory again = read_tum_trajectory(path.string());
  ASSERT_EQ(again.size(), est.size());
  EXPECT_NEAR(compute_ate(gt, again).translation_m.rmse, compute_ate(gt, est).translation_m.rmse,
              1e-9);
}

}  // namespace
}  // namespace slamadapt::slam
