// Tests of the active-SLAM motion planner (Algorithm 1) on plain values: the choice against a
// brute-force argmin, rho = 0, the exclusion and fallback rules, the fixed-translation mode, the
// goal term and the random-walk baseline.
#include "slamadapt/policies/motion_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

namespace slamadapt::policies {
namespace {

using Poses = std::array<Eigen::Isometry3d, kCandidateCount>;
using Predictions = std::array<CandidatePrediction, kCandidateCount>;

/// The paper's histogram cost (the default is the flow cost; tests of either say which).
PlannerOptions kl_options() {
  PlannerOptions o;
  o.cost_measure = PlanCost::kHistogramKl;
  return o;
}

Eigen::Isometry3d start_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).matrix();
  T.translation() = Eigen::Vector3d(1.0, 2.0, 1.5);
  return T;
}

// Predictions whose divergence grows with the size of the motion (as a real map's do): the
// none/none candidate predicts the reference exactly.
Predictions growing_with_motion(const PlannerOptions& o) {
  Predictions p{};
  for (int i = 0; i < kCandidateCount; ++i) {
    const Motion m = Motion::from_index(i);
    const double t = m.translation == Translation::kNone ? 0.0 : 1.0;
    const double r = m.rotation == Rotation::kNone ? 0.0 : 1.0;
    p[std::size_t(i)].delta_intensity = 0.3 * o.ms_intensity * (t + 1.5 * r) + 0.001 * i;
    p[std::size_t(i)].delta_depth = 0.2 * o.ms_depth * (t + 2.0 * r);
  }
  return p;
}

int brute_force_argmin(const PlannerOptions& o, const Predictions& p) {
  int best = -1;
  double best_cost = 0.0;
  for (int i = 0; i < kCandidateCount; ++i) {
    const auto& q = p[std::size_t(i)];
    if (q.valid_fraction < o.min_valid_fraction) continue;
    const double c = std::abs(q.delta_intensity - o.rho_intensity * o.ms_intensity) +
                     o.lambda * std::abs(q.delta_depth - o.rho_depth * o.ms_depth);
    if (best < 0 || c < best_cost) {
      best = i;
      best_cost = c;
    }
  }
  return best;
}

TEST(MotionPlanner, PicksCandidateWhosePredictedDivergenceIsClosestToTarget) {
  PlannerOptions o = kl_options();
  o.ms_intensity = 0.4;
  o.ms_depth = 0.1;
  o.rho_intensity = 0.5;
  o.rho_depth = 0.5;
  const MotionPlanner planner(o);
  const Poses poses = candidate_poses(start_pose(), o.steps);
  Predictions p{};
  for (int i = 0; i < kCandidateCount; ++i) {  // every candidate far from the target ...
    p[std::size_t(i)].delta_intensity = 0.05 + 0.01 * i;
    p[std::size_t(i)].delta_depth = 0.2;
  }
  const int target = Motion{Translation::kLeft, Rotation::kPitchMinus}.index();
  p[std::size_t(target)].delta_intensity = 0.21;  // ... but this one: near (0.2, 0.05)
  p[std::size_t(target)].delta_depth = 0.06;
  const PlanResult r = planner.plan(start_pose(), poses, p);
  EXPECT_EQ(r.index, target);
  EXPECT_EQ(r.motion, (Motion{Translation::kLeft, Rotation::kPitchMinus}));
  EXPECT_FALSE(r.fallback);
  EXPECT_EQ(r.eligible, kCandidateCount);
  EXPECT_EQ(r.state[std::size_t(target)], CandidateState::kChosen);
  EXPECT_NEAR(r.cost[std::size_t(target)], 0.01 + 0.01, 1e-12);
}

TEST(MotionPlanner, ChoiceEqualsBruteForceArgminOnRandomPredictions) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    PlannerOptions o = kl_options();
    o.rho_intensity = u(rng);
    o.rho_depth = u(rng);
    o.lambda = 2.0 * u(rng);
    o.ms_intensity = 0.05 + u(rng);
    o.ms_depth = 0.05 + u(rng);
    o.min_valid_fraction = 0.3;
    const MotionPlanner planner(o);
    const Poses poses = candidate_poses(start_pose(), o.steps);
    Predictions p{};
    for (auto& q : p) {
      q.delta_intensity = u(rng);
      q.delta_depth = u(rng);
      q.valid_fraction = u(rng);
    }
    const int oracle = brute_force_argmin(o, p);
    const PlanResult r = planner.plan(start_pose(), poses, p);
    if (oracle >= 0) {
      EXPECT_EQ(r.index, oracle) << "trial " << trial;
      EXPECT_FALSE(r.fallback);
    } else {
      EXPECT_TRUE(r.fallback);
    }
  }
}

TEST(MotionPlanner, FlowCostPicksTheMotionWhoseFlowIsClosestToRhoMF) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    PlannerOptions o;
    o.cost_measure = PlanCost::kFlow;
    o.rho_flow = u(rng);
    o.ms_flow_px = 1.0 + 10.0 * u(rng);
    o.min_valid_fraction = 0.3;
    const MotionPlanner planner(o);
    const Poses poses = candidate_poses(start_pose(), o.steps);
    Predictions p{};
    int oracle = -1;
    double best = 0.0;
    for (int i = 0; i < kCandidateCount; ++i) {
      auto& q = p[std::size_t(i)];
      q.delta_intensity = u(rng);  // the histogram terms must not matter
      q.delta_depth = u(rng);
      q.valid_fraction = u(rng);
      q.flow_px = 12.0 * u(rng);
      q.flow_valid = true;
      const double c = std::abs(q.flow_px - o.rho_flow * o.ms_flow_px);
      if (q.valid_fraction >= o.min_valid_fraction && (oracle < 0 || c < best)) {
        oracle = i;
        best = c;
      }
    }
    const PlanResult r = planner.plan(start_pose(), poses, p);
    if (oracle >= 0) {
      EXPECT_EQ(r.index, oracle) << "trial " << trial;
      EXPECT_NEAR(r.cost[std::size_t(oracle)], best, 1e-12);
    } else {
      EXPECT_TRUE(r.fallback);
    }
  }
}

TEST(MotionPlanner, FlowCostExcludesPredictionsWithoutFlow) {
  PlannerOptions o;
  EXPECT_EQ(o.cost_measure, PlanCost::kFlow);  // the default
  o.ms_flow_px = 4.0;
  const MotionPlanner planner(o);
  const Poses poses = candidate_poses(start_pose(), o.steps);
  Predictions p{};
  for (auto& q : p) {
    q.flow_px = 10.0;
    q.flow_valid = true;
  }
  const int target = Motion{Translation::kUp, Rotation::kYawPlus}.index();
  p[std::size_t(target)].flow_px = 2.0;  // exactly rho M_F, but not measured:
  p[std::size_t(target)].flow_valid = false;
  const PlanResult r = planner.plan(start_pose(), poses, p);
  EXPECT_EQ(r.state[std::size_t(target)], CandidateState::kPredictionFailed);
  EXPECT_NE(r.index, target);
  p[std::size_t(target)].flow_valid = true;
  EXPECT_EQ(planner.plan(start_pose(), poses, p).index, target);
  EXPECT_EQ(parse_plan_cost("flow"), PlanCost::kFlow);
  EXPECT_EQ(parse_plan_cost("kl"), PlanCost::kHistogramKl);
  EXPECT_FALSE(parse_plan_cost("KL").has_value());
  PlannerOptions bad = o;
  bad.ms_flow_px = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(MotionPlanner, RhoZeroKeepsTheCameraStill) {
  PlannerOptions o = kl_options();
  o.rho_intensity = 0.0;
  o.rho_depth = 0.0;
  const MotionPlanner planner(o);
  const Poses poses = candidate_poses(start_pose(), o.steps);
  const PlanResult r = planner.plan(start_pose(), poses, growing_with_motion(o));
  EXPECT_EQ(r.motion, (Motion{Translation::kNone, Rotation::kNone}));

  // With rho = 1 the same predictions make it move.
  o.rho_intensity = 1.0;
  o.rho_depth = 1.0;
  const PlanResult moving = MotionPlanner(o).plan(start_pose(), poses, growing_with_motion(o));
  EXPECT_NE(moving.index, 0);
}

TEST(MotionPlanner, ExcludedCandidatesAreNeverChosen) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    PlannerOptions o = kl_options();
    o.min_valid_fraction = 0.5;
    o.allowed_rotations[std::size_t(Rotation::kRollPlus)] = false;
    o.allowed_translations[std::size_t(Translation::kUp)] = false;
    // A box that cuts off the candidates moving along world +x.
    const Eigen::Isometry3d T = start_pose();
    o.allowed_box_world = Eigen::AlignedBox3d(T.translation() - Eigen::Vector3d::Constant(1.0),
                                              T.translation() + Eigen::Vector3d(0.01, 1.0, 1.0));
    const MotionPlanner planner(o);
    const Poses poses = candidate_poses(T, o.steps);
    Predictions p{};
    for (auto& q : p) {
      q.delta_intensity = u(rng);
      q.delta_depth = u(rng);
      q.valid_fraction = u(rng);
      q.ok = u(rng) > 0.1;
    }
    // The excluded ones get the ideal divergence, so only the rules keep them out.
    for (int i = 0; i < kCandidateCount; ++i) {
      const Motion m = Motion::from_index(i);
      if (p[std::size_t(i)].valid_fraction < 0.5 || !p[std::size_t(i)].ok ||
          m.rotation == Rotation::kRollPlus || m.translation == Translation::kUp) {
        p[std::size_t(i)].delta_intensity = o.rho_intensity * o.ms_intensity;
        p[std::size_t(i)].delta_depth = o.rho_depth * o.ms_depth;
      }
    }
    const PlanResult r = planner.plan(T, poses, p);
    ASSERT_GE(r.index, 0);
    if (r.fallback) continue;
    const auto k = std::size_t(r.index);
    EXPECT_GE(p[k].valid_fraction, 0.5);
    EXPECT_TRUE(p[k].ok);
    EXPECT_NE(r.motion.rotation, Rotation::kRollPlus);
    EXPECT_NE(r.motion.translation, Translation::kUp);
    EXPECT_TRUE(o.allowed_box_world->contains(poses[k].translation()));
    for (int i = 0; i < kCandidateCount; ++i) {
      const CandidateState s = r.state[std::size_t(i)];
      if (s == CandidateState::kEligible) {
        EXPECT_GE(r.cost[std::size_t(i)], r.cost[k]);
      }
    }
  }
}

TEST(MotionPlanner, FallsBackToMostValidOrStillWhenAllAreLowValid) {
  PlannerOptions o = kl_options();
  o.min_valid_fraction = 0.9;
  const Poses poses = candidate_poses(start_pose(), o.steps);
  Predictions p{};
  for (int i = 0; i < kCandidateCount; ++i) p[std::size_t(i)].valid_fraction = 0.01 * i;
  p[17].valid_fraction = 0.8;
  const PlanResult most = MotionPlanner(o).plan(start_pose(), poses, p);
  EXPECT_TRUE(most.fallback);
  EXPECT_EQ(most.eligible, 0);
  EXPECT_EQ(most.index, 17);

  o.fallback = FallbackRule::kStayStill;
  const PlanResult still = MotionPlanner(o).plan(start_pose(), poses, p);
  EXPECT_TRUE(still.fallback);
  EXPECT_EQ(still.index, 0);
}

TEST(MotionPlanner, CallbackIsAskedOnlyForScreenedInCandidates) {
  PlannerOptions o = kl_options();
  for (int t = 1; t < kTranslationCount; ++t) o.allowed_translations[std::size_t(t)] = false;
  const MotionPlanner planner(o);
  const Poses poses = candidate_poses(start_pose(), o.steps);
  std::set<int> asked;
  const PlanResult r = planner.plan(start_pose(), poses, [&](int i, const Eigen::Isometry3d&) {
    asked.insert(i);
    CandidatePrediction q;
    q.delta_intensity = 0.01 * i;
    return q;
  });
  EXPECT_EQ(asked, (std::set<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(r.motion.translation, Translation::kNone);
}

TEST(MotionPlanner, MotionsMoveAlongTheCameraAxes) {
  MotionSteps s;
  s.translation_m = 0.1;
  s.rotation_rad = 0.2;
  const Eigen::Isometry3d T = start_pose();
  const Poses poses = candidate_poses(T, s);
  const auto at = [&](Translation t, Rotation r) {
    return poses[std::size_t(Motion{t, r}.index())];
  };
  const Eigen::Vector3d forward_world = T.linear().col(2);
  EXPECT_TRUE(at(Translation::kForward, Rotation::kNone)
                  .translation()
                  .isApprox(T.translation() + 0.1 * forward_world));
  EXPECT_TRUE(at(Translation::kUp, Rotation::kNone)
                  .translation()
                  .isApprox(T.translation() - 0.1 * T.linear().col(1)));
  // Yaw+ turns the optical axis towards the camera's right (+x).
  const Eigen::Vector3d z_cam =
      T.linear().transpose() * at(Translation::kNone, Rotation::kYawPlus).linear().col(2);
  EXPECT_GT(z_cam.x(), 0.15);
  EXPECT_NEAR(std::acos(z_cam.z()), 0.2, 1e-9);
  // Fixed translation: every candidate is at the same place, rotations differ.
  const Poses fixed = candidate_poses(T, s, Eigen::Vector3d(0.05, 0.0, 0.0));
  for (const auto& P : fixed) {
    EXPECT_TRUE(P.translation().isApprox(T.translation() + Eigen::Vector3d(0.05, 0.0, 0.0)));
  }
  EXPECT_EQ(to_string(Motion{Translation::kForward, Rotation::kYawMinus}), "forward/yaw-");
  for (int i = 0; i < kCandidateCount; ++i) EXPECT_EQ(Motion::from_index(i).index(), i);
}

TEST(MotionPlanner, GoalTermBreaksTiesTowardsTheGoal) {
  PlannerOptions o = kl_options();
  o.goal_direction_world = start_pose().linear().col(0);  // the camera's right
  o.goal_weight = 0.5;
  const Poses poses = candidate_poses(start_pose(), o.steps);
  Predictions p{};  // all equal
  const PlanResult r = MotionPlanner(o).plan(start_pose(), poses, p);
  EXPECT_EQ(r.motion.translation, Translation::kRight);
}

TEST(MotionPlanner, RejectsBadOptions) {
  PlannerOptions o = kl_options();
  o.ms_intensity = 0.0;
  EXPECT_THROW(MotionPlanner{o}, std::invalid_argument);
  o = {};
  o.min_valid_fraction = 1.5;
  EXPECT_THROW(MotionPlanner{o}, std::invalid_argument);
  o = {};
  o.steps.rotation_rad = -1.0;
  EXPECT_THROW(MotionPlanner{o}, std::invalid_argument);
  o = {};
  o.rho_intensity = std::nan("");
  EXPECT_THROW(MotionPlanner{o}, std::invalid_argument);
}

TEST(RandomWalkPlanner, IsSeededAndStaysInsideTheScreen) {
  PlannerOptions o = kl_options();
  o.allowed_translations[std::size_t(Translation::kDown)] = false;
  const Poses poses = candidate_poses(start_pose(), o.steps);
  RandomWalkPlanner a(o, 3), b(o, 3), c(o, 4);
  std::set<int> seen;
  int differs = 0;
  for (int i = 0; i < 500; ++i) {
    const PlanResult ra = a.plan(poses);
    const PlanResult rb = b.plan(poses);
    const PlanResult rc = c.plan(poses);
    EXPECT_EQ(ra.index, rb.index);
    differs += ra.index != rc.index;
    EXPECT_NE(ra.motion.translation, Translation::kDown);
    seen.insert(ra.index);
  }
  EXPECT_EQ(int(seen.size()), kCandidateCount - kRotationCount);
  EXPECT_GT(differs, 400);
}

}  // namespace
}  // namespace slamadapt::policies
