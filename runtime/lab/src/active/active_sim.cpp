// The closed loop of active_sim.hpp.
#include "slamadapt/runtime/lab/active_sim.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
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

/// The planner options of a run: the workspace box defaults to the room shrunk by room_margin_m,
/// and kFixedTranslation masks every translation but the first.
pol::PlannerOptions run_planner_options(const ActiveSimOptions& options,
                                        const Eigen::Vector3d& room) {
  pol::PlannerOptions po = options.planner_options;
  if (!po.allowed_box_world) {
    const Eigen::Vector3d m = Eigen::Vector3d::Constant(options.room_margin_m);
    po.allowed_box_world = Eigen::AlignedBox3d(m, room - m);
  }
  if (options.mode == MotionMode::kFixedTranslation) {
    for (int t = 1; t < pol::kTranslationCount; ++t)
      po.allowed_translations[std::size_t(t)] = false;
  }
  return po;
}

/// kFixedTranslation's world step: fixed_translation_step_m horizontally towards the room's centre
/// from the start pose (along the view direction when the camera starts there); none otherwise.
std::optional<Eigen::Vector3d> fixed_world_step(const ActiveSimOptions& options,
                                                const Eigen::Vector3d& room,
                                                const Eigen::Isometry3d& T_true) {
  if (options.mode != MotionMode::kFixedTranslation) return std::nullopt;
  Eigen::Vector3d d = 0.5 * room - T_true.translation();
  d.z() = 0.0;
  if (d.norm() < 1e-6) {
    d = T_true.linear().col(2);
    d.z() = 0.0;
  }
  return options.fixed_translation_step_m * d.normalized();
}

std::unique_ptr<slam::Pipeline> started_pipeline(const ActiveSimOptions& options,
                                                 const Eigen::Isometry3d& T_true) {
  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline(options.pipeline);
  pipeline->start(options.pipeline_params, T_true);
  return pipeline;
}

RenderOptions camera_render_options(const ActiveSimOptions& options) {
  RenderOptions ro;
  ro.width = options.width;
  ro.height = options.height;
  ro.colour = false;
  ro.noise = options.sensor_noise;
  return ro;
}

CandidatePredictorOptions predictor_options(const ActiveSimOptions& options) {
  CandidatePredictorOptions cpo;
  cpo.method = options.prediction_method;
  cpo.width = options.width / options.prediction_downscale;
  cpo.height = options.height / options.prediction_downscale;
  cpo.intrinsics = Intrinsics{}.scaled(cpo.width / 640.0);
  cpo.camera_pixels_per_prediction_pixel = double(options.width) / cpo.width;
  cpo.reference = options.reference;
  cpo.flow_of_parts = options.flow_of_parts;
  return cpo;
}

/// The camera frames' divergence (the paper's two) and the flow of the true motion between them.
DivergenceOptions frame_divergence_options() {
  DivergenceOptions frame_divergence;
  frame_divergence.measures.add(Measure::kFlow);
  frame_divergence.lowres_factor = 4;
  return frame_divergence;
}

using CandidatePoses = std::array<Eigen::Isometry3d, pol::kCandidateCount>;

/// One closed-loop run: the world and the true camera, the SLAM side (pipeline, predictor,
/// planners) and the result being built. Members are set up in declaration order.
class ActiveLoop {
 public:
  explicit ActiveLoop(const ActiveSimOptions& options)
      : options_(options),
        scene_(SyntheticScene::generate(options.preset, options.seed)),
        room_(scene_.room_size_m()),
        T_true_(SyntheticTrajectory(options.preset, options.seed).T_world_cam(0.0)),
        po_(run_planner_options(options, room_)),
        fixed_step_(fixed_world_step(options, room_, T_true_)),
        active_(po_),
        random_(po_, options.seed * 7919u + 17u),
        pipeline_(started_pipeline(options, T_true_)),
        ro_(camera_render_options(options)),
        k_cam_(Intrinsics{}.scaled(options.width / 640.0)),
        predictor_(*pipeline_, predictor_options(options)),
        histogram_cost_(po_.cost_measure == pol::PlanCost::kHistogramKl),
        engine_(frame_divergence_options()),
        T_true_prev_(T_true_),
        actuation_rng_(options.seed * 104729u + 3u) {}

  /// Runs every step and the final metrics.
  ActiveSimResult run() {
    for (int step = 0; step < options_.steps; ++step) {
      ActiveStepRecord rec;
      rec.step = step;
      rec.t_s = step / options_.rate_hz;
      const Eigen::Isometry3d T_est = observe(rec);
      if (step + 1 == options_.steps) {
        result_.steps.push_back(rec);
        break;
      }
      const auto t_plan = Clock::now();  // the candidates' poses are part of the planning time
      const CandidatePoses poses = pol::candidate_poses(T_est, po_.steps, fixed_step_);
      const pol::PlanResult plan = plan_step(rec, T_est, poses, t_plan);
      record_plan(plan, rec);
      if (plan.index >= 0) act(T_est, poses[std::size_t(plan.index)], rec);
      result_.steps.push_back(rec);
    }
    finish();
    return std::move(result_);
  }

 private:
  /// Renders the true view, tracks it, and records the outcome and the frame's actual divergence
  /// from the previous one. Returns the estimated pose.
  Eigen::Isometry3d observe(ActiveStepRecord& rec) {
    ro_.noise_seed = options_.seed * 1000003u + std::uint64_t(rec.step);
    scene_.render(T_true_, k_cam_, frame_, ro_);
    frame_.t_s = rec.t_s;
    frame_.index = rec.step;

    const auto t0 = Clock::now();
    const slam::TrackResult tr = pipeline_->process(frame_);
    rec.slam_ms = ms_since(t0);
    rec.status = tr.status;
    rec.inlier_fraction = tr.quality.inlier_fraction;
    rec.model_coverage = tr.quality.model_coverage;
    result_.lost_frames += tr.status == slam::TrackingStatus::kLost;
    result_.degraded_frames += tr.status == slam::TrackingStatus::kDegraded;
    const Eigen::Isometry3d T_est = tr.T_world_cam;
    result_.estimate.push_back(slam::StampedPose::from_isometry(rec.t_s, T_est));
    result_.truth.push_back(slam::StampedPose::from_isometry(rec.t_s, T_true_));

    if (engine_.compute_signature(frame_, sig_frame_) == DivergenceStatus::kOk && rec.step > 0) {
      MotionHint hint;
      hint.T_ref_cur = T_true_prev_.inverse() * T_true_;
      const Divergence d = engine_.divergence(sig_frame_, sig_prev_, hint);
      rec.actual_delta_intensity = d.intensity;
      rec.actual_delta_depth = d.depth;
      rec.actual_flow_px = d.flow;
    }
    std::swap(sig_frame_, sig_prev_);
    T_true_prev_ = T_true_;
    return T_est;
  }

  /// Chooses the next motion among `poses` (rec.plan_ms: the time since `t0`), fills the chosen
  /// candidate's prediction for the record, and the figure's panel at options.panel_step.
  pol::PlanResult plan_step(ActiveStepRecord& rec, const Eigen::Isometry3d& T_est,
                            const CandidatePoses& poses, Clock::time_point t0) {
    const bool random_walk = options_.planner == PlannerKind::kRandom;
    std::optional<PredictionPanel> panel;
    if (rec.step == options_.panel_step) {
      panel.emplace();
      panel->step = rec.step;
    }
    const pol::PredictFn predict = [&](int index, const Eigen::Isometry3d& pose) {
      return predictor_.predict(
          pose, histogram_cost_ || panel, panel ? &panel->images[std::size_t(index)] : nullptr);
    };
    pol::PlanResult plan;
    if (options_.planner == PlannerKind::kActive) {
      predictor_.begin(T_est, frame_);
      plan = active_.plan(T_est, poses, predict);
    } else {
      plan = random_.plan(poses);
    }
    rec.plan_ms = ms_since(t0);
    plan_ms_sum_ += rec.plan_ms;
    ++plans_;
    if (random_walk && (panel || plan.index >= 0)) {
      predictor_.begin(T_est, frame_);  // for the record and the figure only (not timed)
    }
    if (panel && random_walk) {
      // The figure for the random walk: what Algorithm 1 would have seen.
      const pol::PlanResult seen = active_.plan(T_est, poses, predict);
      panel->plan = seen;
      panel->plan.state = plan.state;
    }
    if (plan.index >= 0 && (!histogram_cost_ || random_walk)) {
      // For the record (not timed): the chosen motion's prediction in every measure.
      plan.prediction[std::size_t(plan.index)] =
          predictor_.predict(poses[std::size_t(plan.index)], true);
    }
    if (panel) {
      if (options_.planner == PlannerKind::kActive) panel->plan = plan;
      result_.panel = std::move(panel);
    }
    return plan;
  }

  void record_plan(const pol::PlanResult& plan, ActiveStepRecord& rec) {
    rec.chosen = plan.index;
    rec.fallback = plan.fallback;
    rec.eligible = plan.eligible;
    result_.fallback_steps += plan.fallback;
    if (plan.index < 0) return;
    const auto k = std::size_t(plan.index);
    rec.motion = pol::to_string(plan.motion);
    rec.predicted_delta_intensity = plan.prediction[k].delta_intensity;
    rec.predicted_delta_depth = plan.prediction[k].delta_depth;
    rec.predicted_valid_fraction = plan.prediction[k].valid_fraction;
    rec.predicted_flow_px = plan.prediction[k].flow_px;
    rec.cost = plan.cost[k];
  }

  /// Act: the chosen relative motion (estimate to `chosen`) on the true camera, with actuation
  /// noise; not executed (blocked) when it would leave the room or come too close to a surface.
  void act(const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& chosen,
           ActiveStepRecord& rec) {
    Eigen::Isometry3d T_rel = T_est.inverse() * chosen;
    if (options_.actuation_sigma_m > 0.0 || options_.actuation_sigma_rad > 0.0) {
      T_rel = T_rel * actuation_noise();
    }
    Eigen::Isometry3d T_next = T_true_ * T_rel;
    if (fixed_step_) {  // the line is followed in the world frame (an arm's commanded path)
      T_next.translation() =
          T_true_.translation() + *fixed_step_ +
          T_true_.linear() * (T_rel.translation() - T_est.linear().transpose() * *fixed_step_);
    }
    const Eigen::Vector3d p = T_next.translation();
    const bool inside = (p.array() > 0.0).all() && (p.array() < room_.array()).all();
    if (!inside || scene_.signed_distance(p) < options_.min_clearance_m) {
      rec.blocked = true;
      ++result_.blocked_motions;
    } else {
      result_.path_length_m += (p - T_true_.translation()).norm();
      result_.rotation_deg += rotation_angle_deg(T_true_, T_next);
      T_true_ = T_next;
    }
  }

  Eigen::Isometry3d actuation_noise() {
    Eigen::Isometry3d noise = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d w(gauss_(actuation_rng_), gauss_(actuation_rng_), gauss_(actuation_rng_));
    const Eigen::Vector3d v(gauss_(actuation_rng_), gauss_(actuation_rng_), gauss_(actuation_rng_));
    const Eigen::Vector3d rot = options_.actuation_sigma_rad * w;
    if (rot.norm() > 0.0) noise.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).matrix();
    noise.translation() = options_.actuation_sigma_m * v;
    return noise;
  }

  void finish() {
    result_.failed = result_.lost_frames > 0;
    result_.mean_plan_ms = plans_ > 0 ? plan_ms_sum_ / plans_ : 0.0;
    result_.ate_rmse_m = slam::compute_ate(result_.truth, result_.estimate).translation_m.rmse;
    if (options_.map_metrics) {
      const MapScore score = score_map(*pipeline_, scene_, result_.truth);
      result_.map_points = score.map_points;
      result_.rer_mean_m = score.rer_mean_m;
      result_.rer_rmse_m = score.rer_rmse_m;
      result_.rcm = score.rcm;
      result_.map_metrics = score.measured;
    }
  }

  const ActiveSimOptions& options_;
  const SyntheticScene scene_;
  const Eigen::Vector3d room_;
  Eigen::Isometry3d T_true_;
  const pol::PlannerOptions po_;
  const std::optional<Eigen::Vector3d> fixed_step_;
  const pol::MotionPlanner active_;
  pol::RandomWalkPlanner random_;
  std::unique_ptr<slam::Pipeline> pipeline_;
  RenderOptions ro_;
  const Intrinsics k_cam_;
  CandidatePredictor predictor_;
  const bool histogram_cost_;
  const DivergenceEngine engine_;
  FrameSignature sig_frame_, sig_prev_;
  Eigen::Isometry3d T_true_prev_;
  std::mt19937_64 actuation_rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  ActiveSimResult result_;
  Frame frame_;
  double plan_ms_sum_ = 0.0;
  int plans_ = 0;
};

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
  ActiveLoop loop(options);
  return loop.run();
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
