// The closed loop of active_sim.hpp.
#include "slamadapt/runtime/lab/active_sim.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>

#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/lab/map_score.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/metrics.hpp"

namespace slamadapt::runtime {
namespace {

using Clock = std::chrono::steady_clock;
namespace pol = slamadapt::policies;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double rotation_angle_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

}  // namespace

std::optional<PlannerKind> parse_planner_kind(std::string_view s) {
  if (s == "active") return PlannerKind::kActive;
  if (s == "random") return PlannerKind::kRandom;
  return std::nullopt;
}
std::optional<MotionMode> parse_motion_mode(std::string_view s) {
  if (s == "free") return MotionMode::kFree;
  if (s == "fixed-translation") return MotionMode::kFixedTranslation;
  return std::nullopt;
}
std::string_view to_string(PlannerKind k) {
  return k == PlannerKind::kActive ? "active" : "random";
}
std::string_view to_string(MotionMode m) {
  return m == MotionMode::kFree ? "free" : "fixed-translation";
}

void ActiveSimOptions::validate() const {
  const auto bad = [](const char* field, const char* rule) {
    throw std::invalid_argument(std::string("ActiveSimOptions.") + field + ": " + rule);
  };
  if (width < 16 || height < 16) bad("width/height", "must be >= 16");
  if (steps < 3) bad("steps", "must be >= 3 (ATE needs 3 poses)");
  if (!(rate_hz > 0.0)) bad("rate_hz", "must be > 0");
  if (prediction_downscale < 1 || width / prediction_downscale < 16 ||
      height / prediction_downscale < 16)
    bad("prediction_downscale", "must be >= 1 and leave predictions of at least 16x16");
  if (prediction_method == PredictionMethod::kWarp &&
      (width / prediction_downscale < 32 || height / prediction_downscale < 32))
    bad("prediction_downscale",
        "with the warp (its reference is every 2nd pixel) predictions must be at least 32x32");
  if (!(fixed_translation_step_m > 0.0)) bad("fixed_translation_step_m", "must be > 0");
  if (!(actuation_sigma_m >= 0.0) || !(actuation_sigma_rad >= 0.0))
    bad("actuation_sigma_m/rad", "must be >= 0");
  if (!(room_margin_m >= 0.0)) bad("room_margin_m", "must be >= 0");
  if (!(min_clearance_m >= 0.0)) bad("min_clearance_m", "must be >= 0");
  planner_options.validate();
}

ActiveSimResult run_active_sim(const ActiveSimOptions& options) {
  options.validate();
  const SyntheticScene scene = SyntheticScene::generate(options.preset, options.seed);
  const SyntheticTrajectory trajectory(options.preset, options.seed);
  const Eigen::Vector3d room = scene.room_size_m();

  pol::PlannerOptions po = options.planner_options;
  if (!po.allowed_box_world) {
    const Eigen::Vector3d m = Eigen::Vector3d::Constant(options.room_margin_m);
    po.allowed_box_world = Eigen::AlignedBox3d(m, room - m);
  }
  Eigen::Isometry3d T_true = trajectory.T_world_cam(0.0);
  std::optional<Eigen::Vector3d> fixed_step;
  if (options.mode == MotionMode::kFixedTranslation) {
    for (int t = 1; t < pol::kTranslationCount; ++t)
      po.allowed_translations[std::size_t(t)] = false;
    Eigen::Vector3d d = 0.5 * room - T_true.translation();
    d.z() = 0.0;
    if (d.norm() < 1e-6) {
      d = T_true.linear().col(2);
      d.z() = 0.0;
    }
    fixed_step = options.fixed_translation_step_m * d.normalized();
  }
  const pol::MotionPlanner active(po);
  pol::RandomWalkPlanner random(po, options.seed * 7919u + 17u);

  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline(options.pipeline);
  pipeline->start(options.pipeline_params, T_true);

  RenderOptions ro;
  ro.width = options.width;
  ro.height = options.height;
  ro.colour = false;
  ro.noise = options.sensor_noise;
  const Intrinsics k_cam = Intrinsics{}.scaled(options.width / 640.0);
  CandidatePredictorOptions cpo;
  cpo.method = options.prediction_method;
  cpo.width = options.width / options.prediction_downscale;
  cpo.height = options.height / options.prediction_downscale;
  cpo.intrinsics = Intrinsics{}.scaled(cpo.width / 640.0);
  cpo.camera_pixels_per_prediction_pixel = double(options.width) / cpo.width;
  cpo.reference = options.reference;
  cpo.flow_of_parts = options.flow_of_parts;
  CandidatePredictor predictor(*pipeline, cpo);
  const bool histogram_cost = po.cost_measure == pol::PlanCost::kHistogramKl;

  // The camera frames' divergence (the paper's two) and the flow of the true motion between them.
  DivergenceOptions frame_divergence;
  frame_divergence.measures.add(Measure::kFlow);
  frame_divergence.lowres_factor = 4;
  const DivergenceEngine engine(frame_divergence);
  FrameSignature sig_frame, sig_prev;
  Eigen::Isometry3d T_true_prev = T_true;
  std::mt19937_64 actuation_rng(options.seed * 104729u + 3u);
  std::normal_distribution<double> gauss(0.0, 1.0);

  ActiveSimResult result;
  Frame frame;
  double plan_ms_sum = 0.0;
  int plans = 0;
  for (int step = 0; step < options.steps; ++step) {
    ActiveStepRecord rec;
    rec.step = step;
    rec.t_s = step / options.rate_hz;
    ro.noise_seed = options.seed * 1000003u + std::uint64_t(step);
    scene.render(T_true, k_cam, frame, ro);
    frame.t_s = rec.t_s;
    frame.index = step;

    auto t0 = Clock::now();
    const slam::TrackResult tr = pipeline->process(frame);
    rec.slam_ms = ms_since(t0);
    rec.status = tr.status;
    rec.inlier_fraction = tr.quality.inlier_fraction;
    rec.model_coverage = tr.quality.model_coverage;
    result.lost_frames += tr.status == slam::TrackingStatus::kLost;
    result.degraded_frames += tr.status == slam::TrackingStatus::kDegraded;
    const Eigen::Isometry3d T_est = tr.T_world_cam;
    result.estimate.push_back(slam::StampedPose::from_isometry(rec.t_s, T_est));
    result.truth.push_back(slam::StampedPose::from_isometry(rec.t_s, T_true));

    if (engine.compute_signature(frame, sig_frame) == DivergenceStatus::kOk && step > 0) {
      MotionHint hint;
      hint.T_ref_cur = T_true_prev.inverse() * T_true;
      const Divergence d = engine.divergence(sig_frame, sig_prev, hint);
      rec.actual_delta_intensity = d.intensity;
      rec.actual_delta_depth = d.depth;
      rec.actual_flow_px = d.flow;
    }
    std::swap(sig_frame, sig_prev);
    T_true_prev = T_true;

    if (step + 1 == options.steps) {
      result.steps.push_back(rec);
      break;
    }

    // --- plan ---
    t0 = Clock::now();
    const auto poses = pol::candidate_poses(T_est, po.steps, fixed_step);
    const bool want_panel = step == options.panel_step;
    std::optional<PredictionPanel> panel;
    if (want_panel) {
      panel.emplace();
      panel->step = step;
    }
    const pol::PredictFn predict = [&](int index, const Eigen::Isometry3d& pose) {
      return predictor.predict(
          pose, histogram_cost || panel, panel ? &panel->images[std::size_t(index)] : nullptr);
    };
    pol::PlanResult plan;
    if (options.planner == PlannerKind::kActive) {
      predictor.begin(T_est, frame);
      plan = active.plan(T_est, poses, predict);
    } else {
      plan = random.plan(poses);
    }
    rec.plan_ms = ms_since(t0);
    plan_ms_sum += rec.plan_ms;
    ++plans;
    if (options.planner == PlannerKind::kRandom && (panel || plan.index >= 0)) {
      predictor.begin(T_est, frame);  // for the record and the figure only (not timed)
    }
    if (panel && options.planner == PlannerKind::kRandom) {
      // The figure for the random walk: what Algorithm 1 would have seen.
      const pol::PlanResult seen = active.plan(T_est, poses, predict);
      panel->plan = seen;
      panel->plan.state = plan.state;
    }
    if (plan.index >= 0 && (!histogram_cost || options.planner == PlannerKind::kRandom)) {
      // For the record (not timed): the chosen motion's prediction in every measure.
      plan.prediction[std::size_t(plan.index)] =
          predictor.predict(poses[std::size_t(plan.index)], true);
    }
    if (panel) {
      if (options.planner == PlannerKind::kActive) panel->plan = plan;
      result.panel = std::move(panel);
    }

    rec.chosen = plan.index;
    rec.fallback = plan.fallback;
    rec.eligible = plan.eligible;
    result.fallback_steps += plan.fallback;
    if (plan.index >= 0) {
      const auto k = std::size_t(plan.index);
      rec.motion = pol::to_string(plan.motion);
      rec.predicted_delta_intensity = plan.prediction[k].delta_intensity;
      rec.predicted_delta_depth = plan.prediction[k].delta_depth;
      rec.predicted_valid_fraction = plan.prediction[k].valid_fraction;
      rec.predicted_flow_px = plan.prediction[k].flow_px;
      rec.cost = plan.cost[k];
      // --- act: the same relative motion on the true camera, with actuation noise ---
      Eigen::Isometry3d T_rel = T_est.inverse() * poses[k];
      if (options.actuation_sigma_m > 0.0 || options.actuation_sigma_rad > 0.0) {
        Eigen::Isometry3d noise = Eigen::Isometry3d::Identity();
        const Eigen::Vector3d w(gauss(actuation_rng), gauss(actuation_rng), gauss(actuation_rng));
        const Eigen::Vector3d v(gauss(actuation_rng), gauss(actuation_rng), gauss(actuation_rng));
        const Eigen::Vector3d rot = options.actuation_sigma_rad * w;
        if (rot.norm() > 0.0)
          noise.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).matrix();
        noise.translation() = options.actuation_sigma_m * v;
        T_rel = T_rel * noise;
      }
      Eigen::Isometry3d T_next = T_true * T_rel;
      if (fixed_step) {  // the line is followed in the world frame (an arm's commanded path)
        T_next.translation() =
            T_true.translation() + *fixed_step +
            T_true.linear() * (T_rel.translation() - T_est.linear().transpose() * *fixed_step);
      }
      const Eigen::Vector3d p = T_next.translation();
      const bool inside = (p.array() > 0.0).all() && (p.array() < room.array()).all();
      if (!inside || scene.signed_distance(p) < options.min_clearance_m) {
        rec.blocked = true;
        ++result.blocked_motions;
      } else {
        result.path_length_m += (p - T_true.translation()).norm();
        result.rotation_deg += rotation_angle_deg(T_true, T_next);
        T_true = T_next;
      }
    }
    result.steps.push_back(rec);
  }
  result.failed = result.lost_frames > 0;
  result.mean_plan_ms = plans > 0 ? plan_ms_sum / plans : 0.0;
  result.ate_rmse_m = slam::compute_ate(result.truth, result.estimate).translation_m.rmse;

  if (options.map_metrics) {
    const MapScore score = score_map(*pipeline, scene, result.truth);
    result.map_points = score.map_points;
    result.rer_mean_m = score.rer_mean_m;
    result.rer_rmse_m = score.rer_rmse_m;
    result.rcm = score.rcm;
    result.map_metrics = score.measured;
  }
  return result;
}

void write_active_steps_csv(const std::string& csv_path, const ActiveSimResult& result) {
  std::ofstream out(csv_path);
  if (!out) throw std::runtime_error("cannot open '" + csv_path + "' for writing");
  out << "step,t_s,status,inlier_fraction,model_coverage,actual_delta_i,actual_delta_d,"
         "actual_flow_px,chosen,motion,fallback,eligible,pred_delta_i,pred_delta_d,pred_valid,"
         "pred_flow_px,cost,blocked,plan_ms,slam_ms\n";
  for (const ActiveStepRecord& r : result.steps) {
    const char* st = r.status == slam::TrackingStatus::kOk         ? "ok"
                     : r.status == slam::TrackingStatus::kDegraded ? "degraded"
                                                                   : "lost";
    out << r.step << ',' << r.t_s << ',' << st << ',' << r.inlier_fraction << ','
        << r.model_coverage << ',' << r.actual_delta_intensity << ',' << r.actual_delta_depth << ','
        << r.actual_flow_px << ',' << r.chosen << ',' << r.motion << ',' << int(r.fallback) << ','
        << r.eligible << ',' << r.predicted_delta_intensity << ',' << r.predicted_delta_depth << ','
        << r.predicted_valid_fraction << ',' << r.predicted_flow_px << ',' << r.cost << ','
        << int(r.blocked) << ',' << r.plan_ms << ',' << r.slam_ms << '\n';
  }
  if (!out) throw std::runtime_error("write to '" + csv_path + "' failed");
}

}  // namespace slamadapt::runtime
