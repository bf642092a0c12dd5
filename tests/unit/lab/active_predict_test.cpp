// Candidate predictions on a real kinfu map of the synthetic scene: the one-raycast warp against a
// raycast at each candidate, the none/none identity, the flow's growth with the step, bad options.
#include "slamadapt/runtime/lab/active_predict.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>

#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/slam/factory.hpp"

namespace slamadapt::runtime {
namespace {

namespace pol = slamadapt::policies;

/// kinfu (128^3) after 8 frames of the handheld scene at 160x120.
struct MappedScene {
  SyntheticScene scene = SyntheticScene::generate(SyntheticPreset::kHandheld, 1);
  SyntheticTrajectory trajectory{SyntheticPreset::kHandheld, 1};
  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline("kinfu");
  Frame frame;
  Eigen::Isometry3d T_est = Eigen::Isometry3d::Identity();

  MappedScene() {
    pipeline->start(
        {{"volume_resolution", std::int64_t{128}}, {"compute_size_ratio", std::int64_t{1}}},
        trajectory.T_world_cam(0.0));
    RenderOptions ro;
    ro.colour = false;
    for (int i = 0; i < 8; ++i) {
      scene.render(trajectory.T_world_cam(i / 30.0), Intrinsics{}.scaled(0.25), frame, ro);
      frame.t_s = i / 30.0;
      T_est = pipeline->process(frame).T_world_cam;
    }
  }
};

MappedScene& mapped() {
  static MappedScene m;
  return m;
}

CandidatePredictorOptions small(PredictionMethod method) {
  CandidatePredictorOptions o;
  o.method = method;
  o.width = 80;
  o.height = 60;
  o.intrinsics = Intrinsics{}.scaled(80 / 640.0);
  o.camera_pixels_per_prediction_pixel = 2.0;
  return o;
}

pol::MotionSteps hard_steps() {
  pol::MotionSteps s;
  s.translation_m = 0.03;
  s.rotation_rad = 3.0 * M_PI / 180.0;
  return s;
}

TEST(CandidatePredictor, WarpOfOneRaycastAgreesWithARaycastAtEachCandidate) {
  MappedScene& m = mapped();
  CandidatePredictor warp(*m.pipeline, small(PredictionMethod::kWarp));
  CandidatePredictor raycast(*m.pipeline, small(PredictionMethod::kRaycastEach));
  warp.begin(m.T_est, m.frame);
  raycast.begin(m.T_est, m.frame);
  const auto poses = pol::candidate_poses(m.T_est, hard_steps());
  double worst_valid = 0.0, worst_flow = 0.0;
  for (int i = 0; i < pol::kCandidateCount; ++i) {
    const auto w = warp.predict(poses[std::size_t(i)], true);
    const auto r = raycast.predict(poses[std::size_t(i)], true);
    ASSERT_TRUE(w.ok && r.ok && w.flow_valid && r.flow_valid) << "candidate " << i;
    worst_valid = std::max(worst_valid, std::abs(w.valid_fraction - r.valid_fraction));
    worst_flow = std::max(worst_flow, std::abs(w.flow_px - r.flow_px) / std::max(1.0, r.flow_px));
    EXPECT_GT(r.valid_fraction, 0.3) << "candidate " << i;  // the map covers these views
  }
  EXPECT_LT(worst_valid, 0.12);  // what the warp cannot see: beyond the margin, hidden surface
  EXPECT_LT(worst_flow, 0.1);    // the flow of the sparse reference: within 10 %
  EXPECT_EQ(warp.raycasts(), 1);
  EXPECT_EQ(raycast.raycasts(), 1 + pol::kCandidateCount);
}

TEST(CandidatePredictor, NoMotionPredictsTheReferenceExactly) {
  MappedScene& m = mapped();
  for (const PredictionMethod method : {PredictionMethod::kWarp, PredictionMethod::kRaycastEach}) {
    CandidatePredictor p(*m.pipeline, small(method));
    p.begin(m.T_est, m.frame);
    const auto none = p.predict(m.T_est, true);
    ASSERT_TRUE(none.ok);
    EXPECT_EQ(none.delta_intensity, 0.0) << to_string(method);
    EXPECT_EQ(none.delta_depth, 0.0) << to_string(method);
    EXPECT_NEAR(none.flow_px, 0.0, 1e-3) << to_string(method);
    EXPECT_GT(none.valid_fraction, 0.5);
  }
}

TEST(CandidatePredictor, FlowGrowsWithTheStepAndAnOrbitCancelsIt) {
  MappedScene& m = mapped();
  CandidatePredictor p(*m.pipeline, small(PredictionMethod::kWarp));
  p.begin(m.T_est, m.frame);
  const auto flow_of = [&](pol::Motion motion, const pol::MotionSteps& steps) {
    return p.predict(m.T_est * pol::motion_transform(motion, steps), false).flow_px;
  };
  const pol::MotionSteps hard = hard_steps();
  pol::MotionSteps easy = hard;
  easy.translation_m /= 2;
  easy.rotation_rad /= 2;
  const pol::Motion yaw{pol::Translation::kNone, pol::Rotation::kYawPlus};
  const pol::Motion right{pol::Translation::kRight, pol::Rotation::kNone};
  EXPECT_GT(flow_of(yaw, hard), 1.8 * flow_of(yaw, easy));
  EXPECT_GT(flow_of(yaw, easy), 1.0);
  EXPECT_GT(flow_of(right, hard), flow_of(right, easy));
  // Turning right (yaw+) moves the image left; moving right moves it left too; moving left while
  // turning right (an orbit around the scene) moves the image less than the turn alone.
  const double orbit = flow_of({pol::Translation::kLeft, pol::Rotation::kYawPlus}, hard);
  const double same_way = flow_of({pol::Translation::kRight, pol::Rotation::kYawPlus}, hard);
  EXPECT_LT(orbit, flow_of(yaw, hard));
  EXPECT_GT(same_way, flow_of(yaw, hard));

  // flow_of_parts: the rotation's and the translation's flows add up, an orbit cancels nothing.
  CandidatePredictorOptions parts_options = small(PredictionMethod::kWarp);
  parts_options.flow_of_parts = true;
  CandidatePredictor parts(*m.pipeline, parts_options);
  parts.begin(m.T_est, m.frame);
  const pol::Motion left_yaw{pol::Translation::kLeft, pol::Rotation::kYawPlus};
  const pol::Motion left{pol::Translation::kLeft, pol::Rotation::kNone};
  const double parts_orbit =
      parts.predict(m.T_est * pol::motion_transform(left_yaw, hard), false).flow_px;
  EXPECT_NEAR(parts_orbit, flow_of(yaw, hard) + flow_of(left, hard), 0.05 * parts_orbit);
  EXPECT_GT(parts_orbit, 1.2 * orbit);
}

TEST(CandidatePredictor, PredictsNothingBeforeBeginAndRejectsBadOptions) {
  MappedScene& m = mapped();
  CandidatePredictor p(*m.pipeline, small(PredictionMethod::kWarp));
  EXPECT_FALSE(p.predict(m.T_est, true).ok);
  CandidatePredictorOptions bad = small(PredictionMethod::kWarp);
  bad.reference_stride = 5;
  EXPECT_THROW(CandidatePredictor(*m.pipeline, bad), std::invalid_argument);
  bad = small(PredictionMethod::kWarp);
  bad.warp_margin_px = -1;
  EXPECT_THROW(CandidatePredictor(*m.pipeline, bad), std::invalid_argument);
  bad = small(PredictionMethod::kWarp);
  bad.width = 8;
  EXPECT_THROW(CandidatePredictor(*m.pipeline, bad), std::invalid_argument);
  EXPECT_EQ(parse_prediction_method("warp"), PredictionMethod::kWarp);
  EXPECT_EQ(parse_prediction_method("raycast"), PredictionMethod::kRaycastEach);
  EXPECT_FALSE(parse_prediction_method("both").has_value());
}

}  // namespace
}  // namespace slamadapt::runtime
