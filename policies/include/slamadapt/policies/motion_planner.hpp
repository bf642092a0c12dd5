// Active-SLAM motion planner: Algorithm 1 of Saeedi et al. (ICRA 2017). Of 49 candidate motions
// (7 translations x 7 rotations in the camera's local frame: x right, y down, z forward) it picks
// the one whose predicted new information is closest to a fraction rho of the MS bound:
//   PlanCost::kHistogramKl  argmin_c |delta_I(c) - rho_I M_I| + lambda |delta_D(c) - rho_D M_D|
//   PlanCost::kFlow         argmin_c |F(c) - rho_F M_F|   (F: expected optical flow, camera px)
// plus an optional goal term goal_weight * (1 - cos(displacement, goal_direction_world)); a
// candidate without translation gets goal_weight. The caller predicts each candidate's view (the
// planner never renders). Each candidate ends in one CandidateState; with none eligible the
// FallbackRule decides, and index == -1 when even that leaves nothing. A prediction without valid
// depth counts as delta_D = 0. Ties: the lowest index. Pure logic: no I/O, no threads, no
// allocation in plan(). One planner per camera. Method and defaults: docs/active-slam.md, "The
// planner".
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>

namespace slamadapt::policies {

enum class Translation : std::uint8_t { kNone, kUp, kDown, kLeft, kRight, kForward, kBackward };
enum class Rotation : std::uint8_t {
  kNone,
  kRollPlus,  ///< +angle about the camera z axis (optical axis)
  kRollMinus,
  kPitchPlus,  ///< +angle about the camera x axis (right): looks up (z turns towards -y, y is down)
  kPitchMinus,
  kYawPlus,  ///< +angle about the camera y axis (down): turns right
  kYawMinus,
};
inline constexpr int kTranslationCount = 7;
inline constexpr int kRotationCount = 7;
inline constexpr int kCandidateCount = kTranslationCount * kRotationCount;  // 49

/// One of the 49 motions; index = 7 * translation + rotation (0 = none/none).
struct Motion {
  Translation translation = Translation::kNone;
  Rotation rotation = Rotation::kNone;

  [[nodiscard]] int index() const { return 7 * int(translation) + int(rotation); }
  [[nodiscard]] static Motion from_index(int index);  ///< index in [0, 49); asserts
  friend bool operator==(const Motion&, const Motion&) = default;
};

[[nodiscard]] std::string_view to_string(Translation t);  ///< "none", "up", ..., "backward"
[[nodiscard]] std::string_view to_string(Rotation r);     ///< "none", "roll+", ..., "yaw-"
/// "forward/yaw+".
[[nodiscard]] std::string to_string(Motion m);

/// Step sizes of one motion.
struct MotionSteps {
  double translation_m = 0.015;     ///< length of each non-"none" translation (0.45 m/s at 30 Hz)
  double rotation_rad = 0.0261799;  ///< angle of each non-"none" rotation (1.5 degrees)
  void validate() const;            ///< throws std::invalid_argument: both must be finite and > 0
};

/// The rigid motion T_cam_candidate in the camera's local frame (rotation applied about the camera
/// centre, then the translation along the camera's axes, both in the current camera frame).
[[nodiscard]] Eigen::Isometry3d motion_transform(Motion m, const MotionSteps& steps);

/// T_world_cam * motion_transform(c) for every candidate c. With `fixed_translation_world`, each
/// candidate instead keeps its local rotation and moves by that world-frame displacement (the
/// fixed-translation mode: the camera follows a line, only its rotation is chosen).
[[nodiscard]] std::array<Eigen::Isometry3d, kCandidateCount> candidate_poses(
    const Eigen::Isometry3d& T_world_cam,
    const MotionSteps& steps,
    const std::optional<Eigen::Vector3d>& fixed_translation_world = std::nullopt);

/// What the caller predicted for one candidate.
struct CandidatePrediction {
  bool ok = true;                ///< false: the prediction failed (candidate excluded)
  double delta_intensity = 0.0;  ///< delta_I of the prediction against the reference (nats)
  double delta_depth = 0.0;      ///< delta_D (nats); ignored when !depth_valid
  bool depth_valid = true;
  double valid_fraction = 1.0;  ///< fraction of pixels the map could predict, [0, 1]
  /// Expected optical flow of the candidate motion over the current view, camera pixels (>= 0);
  /// used by PlanCost::kFlow, which treats a prediction without it as failed.
  double flow_px = 0.0;
  bool flow_valid = false;
};

enum class CandidateState : std::uint8_t {
  kEligible,          ///< competed on the cost
  kChosen,            ///< competed and won (or chosen by the fallback rule)
  kMasked,            ///< its translation or rotation is switched off (allowed_*)
  kOutsideBox,        ///< its position leaves allowed_box_world
  kPredictionFailed,  ///< ok == false, a non-finite value, or (kFlow) no valid flow
  kLowValid,          ///< valid_fraction < min_valid_fraction: the map knows too little there
};
[[nodiscard]] std::string_view to_string(CandidateState s);

enum class FallbackRule : std::uint8_t {
  kMostValid,  ///< largest valid fraction among the unmasked, in-box, predicted candidates
  kStayStill,  ///< none/none (if not masked / outside the box)
};

/// What the cost measures a candidate's new information with.
enum class PlanCost : std::uint8_t {
  kHistogramKl,  ///< the paper's: delta_I and delta_D against rho M_I, rho M_D
  kFlow,         ///< the motion-aware one: expected flow against rho_flow M_F
};
[[nodiscard]] std::string_view to_string(PlanCost c);  ///< "kl", "flow"
[[nodiscard]] std::optional<PlanCost> parse_plan_cost(std::string_view s);

struct PlannerOptions {
  /// kFlow by default: in the closed loop the histogram cost steered into motions that lose
  /// tracking, the flow cost did not (docs/active-slam.md, measured).
  PlanCost cost_measure = PlanCost::kFlow;
  double rho_intensity = 0.5;  ///< target fraction of M_I; >= 0
  double rho_depth = 0.5;      ///< target fraction of M_D; >= 0
  /// M_I (nats); > 0. The defaults are the scale of predicted-vs-predicted divergence of one
  /// default step in the synthetic scene (docs/active-slam.md), not a DSE-calibrated bound.
  double ms_intensity = 0.05;
  double ms_depth = 0.1;  ///< M_D (nats); > 0
  double lambda = 1.0;    ///< weight of the depth term; >= 0
  double rho_flow = 0.5;  ///< target fraction of M_F (kFlow); >= 0
  /// M_F (camera pixels, kFlow): the expected flow per frame that the SLAM pipeline tracks; > 0.
  /// Default: measured for kinfu at 160x120 in the synthetic scene (docs/active-slam.md).
  double ms_flow_px = 6.0;
  /// Candidates whose prediction covers less than this fraction of the image are kLowValid.
  double min_valid_fraction = 0.5;
  FallbackRule fallback = FallbackRule::kMostValid;
  MotionSteps steps;
  /// Switch off translations / rotations (true = allowed), indexed by the enum value.
  std::array<bool, kTranslationCount> allowed_translations{
      true, true, true, true, true, true, true};
  std::array<bool, kRotationCount> allowed_rotations{true, true, true, true, true, true, true};
  /// Keep-out rule: candidate positions (world frame) must lie inside this box when set.
  std::optional<Eigen::AlignedBox3d> allowed_box_world;
  /// Global goal direction (world frame, need not be unit) and the weight of the goal term; the
  /// term is off while goal_weight == 0 or no direction is set.
  std::optional<Eigen::Vector3d> goal_direction_world;
  double goal_weight = 0.0;

  void validate() const;  ///< throws std::invalid_argument naming the field and the rule broken
};

struct PlanResult {
  int index = -1;         ///< chosen candidate, -1 when none could be chosen
  Motion motion;          ///< Motion::from_index(index) (none/none when index == -1)
  bool fallback = false;  ///< chosen by the fallback rule (no candidate was eligible)
  int eligible = 0;       ///< candidates that competed on the cost
  std::array<CandidateState, kCandidateCount> state{};
  std::array<double, kCandidateCount> cost{};  ///< cost of every predicted candidate (else 0)
  std::array<CandidatePrediction, kCandidateCount> prediction{};  ///< as given (or default)
};

/// Predicts one candidate: (candidate index, candidate pose T_world_cam) -> prediction.
using PredictFn = std::function<CandidatePrediction(int index, const Eigen::Isometry3d& pose)>;

/// Algorithm 1's choice.
class MotionPlanner {
 public:
  explicit MotionPlanner(const PlannerOptions& options);  ///< validates (throws)

  /// Which candidates need a prediction: not masked and inside the box. `poses` as candidate_poses.
  [[nodiscard]] std::array<CandidateState, kCandidateCount> screen(
      std::span<const Eigen::Isometry3d, kCandidateCount> poses) const;

  /// Chooses from given predictions (entries of screened-out candidates are ignored).
  /// `T_world_cam` is the current pose (for the goal term's displacements).
  [[nodiscard]] PlanResult plan(
      const Eigen::Isometry3d& T_world_cam,
      std::span<const Eigen::Isometry3d, kCandidateCount> poses,
      std::span<const CandidatePrediction, kCandidateCount> predictions) const;

  /// Screens, calls `predict` only for candidates that passed the screen, then chooses.
  [[nodiscard]] PlanResult plan(const Eigen::Isometry3d& T_world_cam,
                                std::span<const Eigen::Isometry3d, kCandidateCount> poses,
                                const PredictFn& predict) const;

  /// The cost of a prediction of candidate `pose` from `T_world_cam` (without the rules above).
  [[nodiscard]] double cost(const Eigen::Isometry3d& T_world_cam,
                            const Eigen::Isometry3d& pose,
                            const CandidatePrediction& p) const;

  [[nodiscard]] const PlannerOptions& options() const { return options_; }

 private:
  PlannerOptions options_;
};

/// The baseline: a uniformly random candidate among those that pass the same screen (mask and
/// box; predictions are not used). Seeded: the same seed gives the same walk.
class RandomWalkPlanner {
 public:
  RandomWalkPlanner(const PlannerOptions& options, std::uint64_t seed);  ///< validates (throws)
  /// index == -1 when every candidate is screened out.
  [[nodiscard]] PlanResult plan(std::span<const Eigen::Isometry3d, kCandidateCount> poses);

 private:
  MotionPlanner screen_;
  std::mt19937_64 rng_;
};

}  // namespace slamadapt::policies
