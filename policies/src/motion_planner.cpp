#include "slamadapt/policies/motion_planner.hpp"

#include <cassert>
#include <cmath>
#include <stdexcept>

namespace slamadapt::policies {
namespace {

constexpr std::array<std::string_view, kTranslationCount> kTranslationNames{
    "none", "up", "down", "left", "right", "forward", "backward"};
constexpr std::array<std::string_view, kRotationCount> kRotationNames{
    "none", "roll+", "roll-", "pitch+", "pitch-", "yaw+", "yaw-"};

// Camera frame: x right, y down, z forward.
Eigen::Vector3d translation_axis(Translation t) {
  switch (t) {
    case Translation::kNone:
      return Eigen::Vector3d::Zero();
    case Translation::kUp:
      return -Eigen::Vector3d::UnitY();
    case Translation::kDown:
      return Eigen::Vector3d::UnitY();
    case Translation::kLeft:
      return -Eigen::Vector3d::UnitX();
    case Translation::kRight:
      return Eigen::Vector3d::UnitX();
    case Translation::kForward:
      return Eigen::Vector3d::UnitZ();
    case Translation::kBackward:
      return -Eigen::Vector3d::UnitZ();
  }
  return Eigen::Vector3d::Zero();
}

Eigen::Matrix3d rotation_of(Rotation r, double angle_rad) {
  switch (r) {
    case Rotation::kNone:
      return Eigen::Matrix3d::Identity();
    case Rotation::kRollPlus:
      return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).matrix();
    case Rotation::kRollMinus:
      return Eigen::AngleAxisd(-angle_rad, Eigen::Vector3d::UnitZ()).matrix();
    case Rotation::kPitchPlus:
      return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitX()).matrix();
    case Rotation::kPitchMinus:
      return Eigen::AngleAxisd(-angle_rad, Eigen::Vector3d::UnitX()).matrix();
    case Rotation::kYawPlus:
      return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitY()).matrix();
    case Rotation::kYawMinus:
      return Eigen::AngleAxisd(-angle_rad, Eigen::Vector3d::UnitY()).matrix();
  }
  return Eigen::Matrix3d::Identity();
}

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

void require(bool ok, const char* field, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string("PlannerOptions.") + field + ": " + rule);
}

}  // namespace

Motion Motion::from_index(int index) {
  assert(index >= 0 && index < kCandidateCount);
  return Motion{Translation(index / kRotationCount), Rotation(index % kRotationCount)};
}

std::string_view to_string(Translation t) { return kTranslationNames[std::size_t(t)]; }
std::string_view to_string(Rotation r) { return kRotationNames[std::size_t(r)]; }
std::string to_string(Motion m) {
  return std::string(to_string(m.translation)) + "/" + std::string(to_string(m.rotation));
}

std::string_view to_string(CandidateState s) {
  switch (s) {
    case CandidateState::kEligible:
      return "eligible";
    case CandidateState::kChosen:
      return "chosen";
    case CandidateState::kMasked:
      return "masked";
    case CandidateState::kOutsideBox:
      return "outside_box";
    case CandidateState::kPredictionFailed:
      return "prediction_failed";
    case CandidateState::kLowValid:
      return "low_valid";
  }
  return "?";
}

std::string_view to_string(PlanCost c) { return c == PlanCost::kFlow ? "flow" : "kl"; }

std::optional<PlanCost> parse_plan_cost(std::string_view s) {
  if (s == "kl") return PlanCost::kHistogramKl;
  if (s == "flow") return PlanCost::kFlow;
  return std::nullopt;
}

void MotionSteps::validate() const {
  if (!(std::isfinite(translation_m) && translation_m > 0.0))
    throw std::invalid_argument("MotionSteps.translation_m: must be finite and > 0");
  if (!(std::isfinite(rotation_rad) && rotation_rad > 0.0))
    throw std::invalid_argument("MotionSteps.rotation_rad: must be finite and > 0");
}

Eigen::Isometry3d motion_transform(Motion m, const MotionSteps& steps) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation_of(m.rotation, steps.rotation_rad);
  T.translation() = steps.translation_m * translation_axis(m.translation);
  return T;
}

std::array<Eigen::Isometry3d, kCandidateCount> candidate_poses(
    const Eigen::Isometry3d& T_world_cam,
    const MotionSteps& steps,
    const std::optional<Eigen::Vector3d>& fixed_translation_world) {
  std::array<Eigen::Isometry3d, kCandidateCount> poses;
  for (int i = 0; i < kCandidateCount; ++i) {
    const Eigen::Isometry3d T_cam_cand = motion_transform(Motion::from_index(i), steps);
    poses[std::size_t(i)] = T_world_cam * T_cam_cand;
    if (fixed_translation_world) {
      poses[std::size_t(i)].translation() = T_world_cam.translation() + *fixed_translation_world;
    }
  }
  return poses;
}

void PlannerOptions::validate() const {
  require(finite_nonneg(rho_intensity), "rho_intensity", "must be finite and >= 0");
  require(finite_nonneg(rho_depth), "rho_depth", "must be finite and >= 0");
  require(
      std::isfinite(ms_intensity) && ms_intensity > 0.0, "ms_intensity", "must be finite and > 0");
  require(std::isfinite(ms_depth) && ms_depth > 0.0, "ms_depth", "must be finite and > 0");
  require(finite_nonneg(lambda), "lambda", "must be finite and >= 0");
  require(finite_nonneg(rho_flow), "rho_flow", "must be finite and >= 0");
  require(std::isfinite(ms_flow_px) && ms_flow_px > 0.0, "ms_flow_px", "must be finite and > 0");
  require(min_valid_fraction >= 0.0 && min_valid_fraction <= 1.0,
          "min_valid_fraction",
          "must be in [0, 1]");
  require(finite_nonneg(goal_weight), "goal_weight", "must be finite and >= 0");
  if (goal_direction_world) {
    require(goal_direction_world->allFinite() && goal_direction_world->norm() > 0.0,
            "goal_direction_world",
            "must be finite and non-zero");
  }
  if (allowed_box_world) {
    require(!allowed_box_world->isEmpty(), "allowed_box_world", "must not be empty");
  }
  steps.validate();
}

MotionPlanner::MotionPlanner(const PlannerOptions& options) : options_(options) {
  options_.validate();
}

std::array<CandidateState, kCandidateCount> MotionPlanner::screen(
    std::span<const Eigen::Isometry3d, kCandidateCount> poses) const {
  std::array<CandidateState, kCandidateCount> state{};
  for (int i = 0; i < kCandidateCount; ++i) {
    const Motion m = Motion::from_index(i);
    CandidateState s = CandidateState::kEligible;
    if (!options_.allowed_translations[std::size_t(m.translation)] ||
        !options_.allowed_rotations[std::size_t(m.rotation)]) {
      s = CandidateState::kMasked;
    } else if (options_.allowed_box_world &&
               !options_.allowed_box_world->contains(poses[std::size_t(i)].translation())) {
      s = CandidateState::kOutsideBox;
    }
    state[std::size_t(i)] = s;
  }
  return state;
}

double MotionPlanner::cost(const Eigen::Isometry3d& T_world_cam,
                           const Eigen::Isometry3d& pose,
                           const CandidatePrediction& p) const {
  double c = 0.0;
  if (options_.cost_measure == PlanCost::kFlow) {
    c = std::abs(p.flow_px - options_.rho_flow * options_.ms_flow_px);
  } else {
    const double target_i = options_.rho_intensity * options_.ms_intensity;
    const double target_d = options_.rho_depth * options_.ms_depth;
    const double delta_d = p.depth_valid ? p.delta_depth : 0.0;
    c = std::abs(p.delta_intensity - target_i) + options_.lambda * std::abs(delta_d - target_d);
  }
  if (options_.goal_weight > 0.0 && options_.goal_direction_world) {
    const Eigen::Vector3d d = pose.translation() - T_world_cam.translation();
    const double n = d.norm();
    const double cos_angle = n > 1e-12 ? d.dot(*options_.goal_direction_world) /
                                             (n * options_.goal_direction_world->norm())
                                       : 0.0;
    c += options_.goal_weight * (1.0 - cos_angle);
  }
  return c;
}

PlanResult MotionPlanner::plan(
    const Eigen::Isometry3d& T_world_cam,
    std::span<const Eigen::Isometry3d, kCandidateCount> poses,
    std::span<const CandidatePrediction, kCandidateCount> predictions) const {
  PlanResult r;
  r.state = screen(poses);
  double best = 0.0;
  for (int i = 0; i < kCandidateCount; ++i) {
    const auto k = std::size_t(i);
    if (r.state[k] != CandidateState::kEligible) continue;
    const CandidatePrediction& p = predictions[k];
    r.prediction[k] = p;
    const bool flow_ok = p.flow_valid && std::isfinite(p.flow_px);
    if (!p.ok || !std::isfinite(p.delta_intensity) ||
        (p.depth_valid && !std::isfinite(p.delta_depth)) || !std::isfinite(p.valid_fraction) ||
        (options_.cost_measure == PlanCost::kFlow && !flow_ok)) {
      r.state[k] = CandidateState::kPredictionFailed;
      continue;
    }
    r.cost[k] = cost(T_world_cam, poses[k], p);
    if (p.valid_fraction < options_.min_valid_fraction) {
      r.state[k] = CandidateState::kLowValid;
      continue;
    }
    ++r.eligible;
    if (r.index < 0 || r.cost[k] < best) {  // strict: ties keep the lowest index
      r.index = i;
      best = r.cost[k];
    }
  }
  if (r.index < 0) {
    r.fallback = true;
    if (options_.fallback == FallbackRule::kStayStill) {
      const CandidateState s0 = r.state[0];
      if (s0 != CandidateState::kMasked && s0 != CandidateState::kOutsideBox) r.index = 0;
    } else {
      double most = -1.0;
      for (int i = 0; i < kCandidateCount; ++i) {
        const auto k = std::size_t(i);
        if (r.state[k] == CandidateState::kLowValid && r.prediction[k].valid_fraction > most) {
          most = r.prediction[k].valid_fraction;
          r.index = i;
        }
      }
    }
  }
  if (r.index >= 0) {
    r.state[std::size_t(r.index)] = CandidateState::kChosen;
    r.motion = Motion::from_index(r.index);
  }
  return r;
}

PlanResult MotionPlanner::plan(const Eigen::Isometry3d& T_world_cam,
                               std::span<const Eigen::Isometry3d, kCandidateCount> poses,
                               const PredictFn& predict) const {
  const std::array<CandidateState, kCandidateCount> state = screen(poses);
  std::array<CandidatePrediction, kCandidateCount> predictions{};
  for (int i = 0; i < kCandidateCount; ++i) {
    const auto k = std::size_t(i);
    if (state[k] == CandidateState::kEligible) predictions[k] = predict(i, poses[k]);
  }
  return plan(T_world_cam, poses, predictions);
}

RandomWalkPlanner::RandomWalkPlanner(const PlannerOptions& options, std::uint64_t seed)
    : screen_(options), rng_(seed) {}

PlanResult RandomWalkPlanner::plan(std::span<const Eigen::Isometry3d, kCandidateCount> poses) {
  PlanResult r;
  r.state = screen_.screen(poses);
  std::array<int, kCandidateCount> open{};
  for (int i = 0; i < kCandidateCount; ++i) {
    if (r.state[std::size_t(i)] == CandidateState::kEligible) open[std::size_t(r.eligible++)] = i;
  }
  if (r.eligible == 0) return r;
  std::uniform_int_distribution<int> pick(0, r.eligible - 1);
  r.index = open[std::size_t(pick(rng_))];
  r.state[std::size_t(r.index)] = CandidateState::kChosen;
  r.motion = Motion::from_index(r.index);
  return r;
}

}  // namespace slamadapt::policies
