// Closed-loop active SLAM in the synthetic world, kept small (160x120, a few steps, a small TSDF).
#include "slamadapt/runtime/lab/active_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

namespace pol = slamadapt::policies;

ActiveSimOptions small_options() {
  ActiveSimOptions o;
  o.width = 160;
  o.height = 120;
  o.prediction_downscale = 2;
  o.steps = 10;
  o.map_metrics = false;
  o.pipeline_params = {{"compute_size_ratio", std::int64_t{1}},
                       {"volume_resolution", std::int64_t{128}}};
  return o;
}

TEST(ActiveSim, ClosedLoopTracksAndWritesItsOutputs) {
  ActiveSimOptions o = small_options();
  o.panel_step = 5;
  o.map_metrics = true;
  const ActiveSimResult r = run_active_sim(o);
  ASSERT_EQ(r.estimate.size(), 10u);
  ASSERT_EQ(r.truth.size(), 10u);
  ASSERT_EQ(r.steps.size(), 10u);
  EXPECT_EQ(r.lost_frames, 0);
  EXPECT_LT(r.ate_rmse_m, 0.06);  // a sanity bound (160x120, 3 cm voxels), not an accuracy claim
  EXPECT_GT(r.path_length_m + r.rotation_deg, 0.0);  // it moved
  EXPECT_TRUE(r.map_metrics);
  EXPECT_GT(r.rcm, 0.0);
  EXPECT_LE(r.rcm, 1.0);
  EXPECT_LT(r.rer_mean_m, 0.05);
  for (int i = 0; i + 1 < 10; ++i) EXPECT_GE(r.steps[std::size_t(i)].chosen, 0);
  ASSERT_TRUE(r.panel.has_value());
  EXPECT_EQ(r.panel->step, 5);

  const std::filesystem::path dir = test::scratch_dir("active_sim");
  write_prediction_panel((dir / "panel.png").string(), *r.panel);
  write_active_steps_csv((dir / "steps.csv").string(), r);
  EXPECT_GT(std::filesystem::file_size(dir / "panel.png"), 1000u);
  EXPECT_GT(std::filesystem::file_size(dir / "steps.csv"), 100u);
}

TEST(ActiveSim, ChosenMotionIsTheOneWhosePredictionIsClosestToRhoM) {
  ActiveSimOptions o = small_options();
  o.planner_options.cost_measure = pol::PlanCost::kHistogramKl;
  o.panel_step = 6;
  o.steps = 8;
  const ActiveSimResult r = run_active_sim(o);
  ASSERT_TRUE(r.panel.has_value());
  const pol::PlanResult& plan = r.panel->plan;
  ASSERT_GE(plan.index, 0);
  ASSERT_FALSE(plan.fallback);
  const auto& po = o.planner_options;
  const auto cost = [&](const pol::CandidatePrediction& p) {
    return std::abs(p.delta_intensity - po.rho_intensity * po.ms_intensity) +
           po.lambda * std::abs((p.depth_valid ? p.delta_depth : 0.0) - po.rho_depth * po.ms_depth);
  };
  const double chosen = cost(plan.prediction[std::size_t(plan.index)]);
  int compared = 0;
  for (int i = 0; i < pol::kCandidateCount; ++i) {
    const auto& p = plan.prediction[std::size_t(i)];
    if (!p.ok || p.valid_fraction < po.min_valid_fraction) continue;
    ++compared;
    EXPECT_LE(chosen, cost(p) + 1e-12) << "candidate " << i;
  }
  EXPECT_GT(compared, 10);  // the real map predicts most candidates
  // The predictions differ (the map is not flat): the choice is not a tie among equals.
  EXPECT_GT(plan.prediction[1].delta_intensity + plan.prediction[5].delta_intensity, 0.0);
}

TEST(ActiveSim, FlowPlannerChoosesTheMotionWhoseFlowIsClosestToRhoMF) {
  ActiveSimOptions o = small_options();  // the default cost: expected flow
  o.panel_step = 6;
  o.steps = 8;
  o.planner_options.steps.translation_m = 0.03;
  o.planner_options.steps.rotation_rad = 3.0 * M_PI / 180.0;
  const ActiveSimResult r = run_active_sim(o);
  ASSERT_TRUE(r.panel.has_value());
  const pol::PlanResult& plan = r.panel->plan;
  ASSERT_GE(plan.index, 0);
  ASSERT_FALSE(plan.fallback);
  const auto& po = o.planner_options;
  const double target = po.rho_flow * po.ms_flow_px;
  const double chosen = std::abs(plan.prediction[std::size_t(plan.index)].flow_px - target);
  int compared = 0;
  double largest = 0.0;
  for (int i = 0; i < pol::kCandidateCount; ++i) {
    const auto& p = plan.prediction[std::size_t(i)];
    if (!p.ok || !p.flow_valid || p.valid_fraction < po.min_valid_fraction) continue;
    ++compared;
    largest = std::max(largest, p.flow_px);
    EXPECT_LE(chosen, std::abs(p.flow_px - target) + 1e-12) << "candidate " << i;
  }
  EXPECT_GT(compared, 10);
  EXPECT_GT(largest, 2.0 * target);  // the candidates span the target: a real choice
  // Every step's record carries the chosen motion's predicted flow and, one step later, the flow
  // of the motion actually executed; both are in camera pixels and agree roughly.
  for (int i = 1; i + 1 < o.steps; ++i) {
    const ActiveStepRecord& s = r.steps[std::size_t(i)];
    const ActiveStepRecord& next = r.steps[std::size_t(i + 1)];
    if (s.blocked) continue;
    EXPECT_NEAR(next.actual_flow_px, s.predicted_flow_px, 0.5 + 0.5 * s.predicted_flow_px)
        << "step " << i;
  }
}

TEST(ActiveSim, RhoZeroKeepsTheCameraStill) {
  ActiveSimOptions o = small_options();
  o.steps = 6;
  o.actuation_sigma_m = 0.0;
  o.actuation_sigma_rad = 0.0;
  o.planner_options.cost_measure = pol::PlanCost::kHistogramKl;
  o.planner_options.rho_intensity = 0.0;
  o.planner_options.rho_depth = 0.0;
  o.planner_options.min_valid_fraction = 0.0;  // no fallback: none/none is always eligible
  const ActiveSimResult still = run_active_sim(o);
  EXPECT_LT(still.path_length_m, 1e-9);
  EXPECT_LT(still.rotation_deg, 1e-6);
  for (int i = 0; i + 1 < o.steps; ++i) EXPECT_EQ(still.steps[std::size_t(i)].chosen, 0);

  o.planner_options.rho_intensity = 0.5;
  o.planner_options.rho_depth = 0.5;
  const ActiveSimResult moving = run_active_sim(o);
  EXPECT_GT(moving.path_length_m + 0.01 * moving.rotation_deg, 0.02);
}

TEST(ActiveSim, FixedTranslationMovesAlongALineAndOnlyRotates) {
  ActiveSimOptions o = small_options();
  o.mode = MotionMode::kFixedTranslation;
  o.actuation_sigma_m = 0.0;
  o.actuation_sigma_rad = 0.0;
  const ActiveSimResult r = run_active_sim(o);
  for (int i = 0; i + 1 < o.steps; ++i) {
    const ActiveStepRecord& s = r.steps[std::size_t(i)];
    ASSERT_GE(s.chosen, 0);
    EXPECT_EQ(pol::Motion::from_index(s.chosen).translation, pol::Translation::kNone);
  }
  // True positions are collinear, a fixed step apart (the planner moves from the estimate, so the
  // step is exact only up to the estimate's rotation error: compare the lengths).
  const Eigen::Vector3d p0 = r.truth.front().t_world_cam;
  const Eigen::Vector3d dir = (r.truth.back().t_world_cam - p0).normalized();
  for (std::size_t i = 1; i < r.truth.size(); ++i) {
    const Eigen::Vector3d d = r.truth[i].t_world_cam - p0;
    EXPECT_LT((d - d.dot(dir) * dir).norm(), 1e-9);
    EXPECT_NEAR((r.truth[i].t_world_cam - r.truth[i - 1].t_world_cam).norm(),
                o.fixed_translation_step_m,
                1e-9);
  }
}

TEST(ActiveSim, RandomWalkIsReproducibleForASeed) {
  ActiveSimOptions o = small_options();
  o.planner = PlannerKind::kRandom;
  o.steps = 6;
  const ActiveSimResult a = run_active_sim(o);
  const ActiveSimResult b = run_active_sim(o);
  for (int i = 0; i + 1 < o.steps; ++i) {
    EXPECT_EQ(a.steps[std::size_t(i)].chosen, b.steps[std::size_t(i)].chosen);
  }
  EXPECT_TRUE(a.truth.back().t_world_cam.isApprox(b.truth.back().t_world_cam));
}

TEST(ActiveSim, RejectsBadOptions) {
  ActiveSimOptions o = small_options();
  o.steps = 2;
  EXPECT_THROW((void)run_active_sim(o), std::invalid_argument);
  o = small_options();
  o.prediction_downscale = 20;
  EXPECT_THROW((void)run_active_sim(o), std::invalid_argument);
  o = small_options();
  o.prediction_downscale = 4;  // 40x30: too small for the warp's half-resolution reference
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.prediction_method = PredictionMethod::kRaycastEach;
  EXPECT_NO_THROW(o.validate());
  o = small_options();
  o.planner_options.lambda = -1.0;
  EXPECT_THROW((void)run_active_sim(o), std::invalid_argument);
}

}  // namespace
}  // namespace slamadapt::runtime
