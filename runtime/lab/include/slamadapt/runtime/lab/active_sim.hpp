// Closed-loop active-SLAM simulation (Saeedi et al. ICRA 2017, Algorithm 1 and Table II).
//
// One run: the synthetic world (SyntheticScene) renders the frame the camera sees at its true pose;
// the SLAM pipeline processes it; the planner picks the next of the 49 candidate motions
// (policies/motion_planner.hpp) from the SLAM side's knowledge only (the estimated pose and the
// map's rendered predictions); the true camera then moves by that same relative motion, optionally
// perturbed by actuation noise. Planners: kActive (Algorithm 1) and kRandom (uniform over the same
// candidates and the same workspace box). Modes: kFree (all 49 motions) and kFixedTranslation (the
// camera moves a fixed world step along a line each frame, only the rotation is chosen).
//
// Prediction of a candidate (active_predict.hpp): the map's view at the candidate pose, by default
// one raycast at the current estimated pose warped to each candidate, at the prediction
// resolution; its signature's divergence against the reference gives delta_I, delta_D, the
// predicted view's valid fraction is the candidate's valid fraction, and the expected flow of the
// candidate motion is the cost of PlanCost::kFlow. Reference
// (PredictionReference): by default the map's prediction at the current estimated pose, rendered
// the same way, so that rendering artefacts (holes are grey level 0 in a prediction, the fused map
// is smoother than a camera frame) appear on both sides and "none/none" has divergence 0;
// kLastFrame compares with the last camera frame itself (downsampled to the prediction size), the
// literal reading of the paper. docs/active-slam.md says what each does.
//
// Safety of the simulated robot: a motion whose true end position would be closer than
// `min_clearance_m` to a surface of the scene is not executed (the camera stays; counted as
// blocked). The planners also keep the estimated position inside the room shrunk by
// `room_margin_m` (the planner's workspace box).
//
// Not on a real-time path: a run allocates freely. The world, sensor noise, actuation noise and the
// random walk are seeded, but a run is not bit-reproducible: the built-in pipeline's parallel
// reductions sum in a scheduling-dependent order, and the planner's discrete choices amplify the
// tiny pose differences.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "slamadapt/policies/motion_planner.hpp"
#include "slamadapt/runtime/lab/active_predict.hpp"
#include "slamadapt/base/frame.hpp"
#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/slam/pipeline.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::runtime {

enum class PlannerKind : std::uint8_t { kActive, kRandom };
enum class MotionMode : std::uint8_t { kFree, kFixedTranslation };

[[nodiscard]] std::optional<PlannerKind> parse_planner_kind(std::string_view s);  // active|random
[[nodiscard]] std::optional<MotionMode> parse_motion_mode(
    std::string_view s);  // free|fixed-translation
[[nodiscard]] std::string_view to_string(PlannerKind k);
[[nodiscard]] std::string_view to_string(MotionMode m);

struct ActiveSimOptions {
  SyntheticPreset preset = SyntheticPreset::kHandheld;  ///< scene layout and start pose (t = 0)
  std::uint64_t seed = 1;  ///< scene, sensor noise, actuation noise and random-walk seed
  int width = 320;         ///< camera frames
  int height = 240;
  int steps = 150;           ///< frames processed (the camera moves steps - 1 times)
  double rate_hz = 30.0;     ///< frame k has t_s = k / rate_hz
  bool sensor_noise = true;  ///< Kinect-like noise on the camera frames
  PlannerKind planner = PlannerKind::kActive;
  MotionMode mode = MotionMode::kFree;
  /// rho, lambda, M, steps, valid-fraction rule, fallback. The box is set by the simulation
  /// (room shrunk by room_margin_m) unless already set; in kFixedTranslation the translations are
  /// masked by the simulation.
  policies::PlannerOptions planner_options;
  /// Predictions are rendered at (width, height) / prediction_downscale. 1 = full resolution.
  int prediction_downscale = 2;
  /// How the candidates are predicted (active_predict.hpp): one raycast warped (default) or a
  /// raycast per candidate (the first implementation, kept for the comparison).
  PredictionMethod prediction_method = PredictionMethod::kWarp;
  PredictionReference reference = PredictionReference::kPredictedCurrent;
  /// CandidatePredictorOptions::flow_of_parts.
  bool flow_of_parts = false;
  /// kFixedTranslation: world step per frame, along the horizontal direction from the start
  /// position to the room centre.
  double fixed_translation_step_m = 0.01;
  /// Actuation noise: per executed motion, Gaussian translation (m, per axis) and rotation (rad,
  /// per axis) applied in the camera frame. 0 = exact actuation.
  double actuation_sigma_m = 0.002;
  double actuation_sigma_rad = 0.002;
  double room_margin_m = 0.3;
  double min_clearance_m = 0.25;
  std::string pipeline = "kinfu";
  slam::ParamSet pipeline_params;  ///< empty = the pipeline's defaults
  /// Capture the 49 predictions of this step for the figure-7 panel (-1: none).
  int panel_step = -1;
  /// Compute RER/RCM at the end (map export + ICP; ~seconds).
  bool map_metrics = true;

  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// One simulated step (the motion chosen after frame `step` was processed).
struct ActiveStepRecord {
  int step = 0;
  double t_s = 0.0;
  slam::TrackingStatus status = slam::TrackingStatus::kOk;  ///< SLAM on this step's frame
  /// SLAM's tracking quality on this step's frame (NaN where the pipeline did not measure it).
  double inlier_fraction = 0.0;
  double model_coverage = 0.0;
  /// Expected optical flow (camera pixels) of the true motion that led from the previous frame to
  /// this one, over the previous frame's depth (0 on step 0): the motion tracking had to follow.
  double actual_flow_px = 0.0;
  /// Divergence of this step's camera frame against the previous one (the information SLAM got).
  double actual_delta_intensity = 0.0;
  double actual_delta_depth = 0.0;
  int chosen = -1;     ///< candidate index, -1 on the last step
  std::string motion;  ///< "forward/yaw+"
  bool fallback = false;
  int eligible = 0;
  double predicted_delta_intensity = 0.0;  ///< of the chosen candidate (0 for kRandom)
  double predicted_delta_depth = 0.0;
  double predicted_valid_fraction = 0.0;
  double predicted_flow_px = 0.0;  ///< expected flow of the chosen motion (both planners)
  double cost = 0.0;
  bool blocked = false;  ///< the motion would have hit the scene: not executed
  double plan_ms = 0.0;  ///< wall time of planning (renders + divergences + choice)
  double slam_ms = 0.0;  ///< wall time of Pipeline::process
};

/// The 49 predictions of one step (figure 7).
struct PredictionPanel {
  int step = -1;
  std::array<IntensityImage, policies::kCandidateCount> images;
  policies::PlanResult plan;
};

struct ActiveSimResult {
  slam::Trajectory estimate;  ///< SLAM's poses, one per step
  slam::Trajectory truth;     ///< true poses, same stamps
  std::vector<ActiveStepRecord> steps;
  int lost_frames = 0;  ///< steps with TrackingStatus::kLost
  int degraded_frames = 0;
  int blocked_motions = 0;
  int fallback_steps = 0;
  bool failed = false;         ///< tracking was lost at least once
  double ate_rmse_m = 0.0;     ///< TUM ATE RMSE of estimate vs truth
  double path_length_m = 0.0;  ///< true camera path length
  double rotation_deg = 0.0;   ///< summed true rotation angle
  bool map_metrics = false;    ///< the fields below were computed
  double rer_mean_m = 0.0;     ///< RER of the map against the exact surface seen along `truth`
  double rer_rmse_m = 0.0;
  double rcm = 0.0;  ///< fraction of that surface within 2 cm of the map
  std::size_t map_points = 0;
  double mean_plan_ms = 0.0;
  std::optional<PredictionPanel> panel;
};

/// Runs one closed loop. Throws std::invalid_argument for bad options and the pipeline's errors.
[[nodiscard]] ActiveSimResult run_active_sim(const ActiveSimOptions& options);

/// Writes the figure-7 panel (7 x 7 grid, rows = translations, columns = rotations, each tile the
/// predicted intensity with its motion, delta_I, delta_D, valid fraction; chosen tile framed green,
/// excluded tiles red) as PNG. Throws std::runtime_error when the file cannot be written.
void write_prediction_panel(const std::string& png_path, const PredictionPanel& panel);

/// The per-step CSV (header + one line per step). Throws std::runtime_error on I/O failure.
void write_active_steps_csv(const std::string& csv_path, const ActiveSimResult& result);

}  // namespace slamadapt::runtime
