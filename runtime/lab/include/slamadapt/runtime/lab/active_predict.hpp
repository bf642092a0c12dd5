// Predictions of the 49 candidate views for the active-SLAM planner (policies/motion_planner.hpp).
//
// Two methods (PredictionMethod):
//  - kRaycastEach (the planner as first built): the map is raycast at every candidate pose, 49
//    raycasts per step.
//  - kWarp (default): the map is raycast once, at the current estimated pose, on a sparse pixel
//    set (every `reference_stride`-th pixel in x and y) with a margin of `warp_margin_px` pixels
//    on every side (same field per pixel, wider view), and that one view is forward-warped into
//    each candidate: every reference pixel with depth is back-projected, moved into the candidate
//    camera, projected, and covers the stride x stride pixels there where it is the nearest (a
//    z-buffer);
//    single-pixel cracks between two valid neighbours (left/right or up/down) are filled with the
//    nearer one. A candidate step is small (a few pixels of flow), so the warp sees almost what a
//    raycast there would; what it cannot see (surface hidden at the current pose, beyond the
//    margin) counts as not predicted, like a hole of the map.
// For each candidate: the valid fraction (pixels predicted), optionally the histogram divergence
// delta_I, delta_D of the prediction against the reference (PredictionReference), and the expected
// optical flow of the candidate motion over the current view: the divergence engine's flow measure
// (Measure::kFlow) on the (sparse) reference prediction with the candidate motion as the hint, in
// camera pixels. The flow needs no image of the candidate at all.
//
// Not thread-safe; one predictor per simulated camera. Buffers are sized on the first step.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>

#include "slamadapt/policies/motion_planner.hpp"
#include "slamadapt/base/frame.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::runtime {

enum class PredictionMethod : std::uint8_t { kRaycastEach, kWarp };
enum class PredictionReference : std::uint8_t { kPredictedCurrent, kLastFrame };

[[nodiscard]] std::optional<PredictionMethod> parse_prediction_method(
    std::string_view s);  // raycast|warp
[[nodiscard]] std::string_view to_string(PredictionMethod m);

struct CandidatePredictorOptions {
  PredictionMethod method = PredictionMethod::kWarp;
  /// Prediction images (both > 0) and their intrinsics.
  int width = 160;
  int height = 120;
  Intrinsics intrinsics = Intrinsics{}.scaled(0.25);
  /// Camera pixels per prediction pixel (> 0): the flow is reported in camera pixels.
  double camera_pixels_per_prediction_pixel = 2.0;
  /// The histogram divergence's reference (see docs/active-slam.md).
  PredictionReference reference = PredictionReference::kPredictedCurrent;
  /// kWarp: the reference raycast is this many pixels wider on every side (>= 0).
  int warp_margin_px = 8;
  /// kWarp: the reference is raycast on every stride-th pixel in x and y (1..4), each of its
  /// points covering stride x stride pixels of the warped view: the one raycast costs 1/stride^2.
  int reference_stride = 2;
  /// The flow as the sum of the rotation's and the translation's flows (no cancellation between
  /// them, e.g. in an orbit) instead of the flow of the whole motion.
  bool flow_of_parts = false;

  void validate() const;  ///< throws std::invalid_argument naming the field
};

class CandidatePredictor {
 public:
  /// `pipeline` must outlive the predictor. Validates (throws std::invalid_argument).
  CandidatePredictor(const slam::Pipeline& pipeline, const CandidatePredictorOptions& options);
  ~CandidatePredictor();
  CandidatePredictor(const CandidatePredictor&) = delete;
  CandidatePredictor& operator=(const CandidatePredictor&) = delete;

  /// Starts a planning step at the estimated pose `T_world_cam`: renders the reference (the one
  /// raycast of kWarp). `last_frame` is the camera frame (used only by PredictionReference::
  /// kLastFrame).
  void begin(const Eigen::Isometry3d& T_world_cam, const Frame& last_frame);

  /// The prediction of candidate pose `T_world_cand` (begin() first). `histogram`: also compute
  /// delta_I, delta_D (a signature of the predicted view); otherwise they are 0 and the view is
  /// rendered only when `image` is given. `image`: receives the predicted intensity.
  [[nodiscard]] policies::CandidatePrediction predict(const Eigen::Isometry3d& T_world_cand,
                                                      bool histogram,
                                                      IntensityImage* image = nullptr);

  /// Raycasts of the map since construction (1 per step for kWarp, 50 for kRaycastEach).
  [[nodiscard]] long raycasts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamadapt::runtime
