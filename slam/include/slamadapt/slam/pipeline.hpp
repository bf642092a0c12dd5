// The SLAM interface the runtime drives.
//
// One pipeline instance is owned by one thread (the runtime's SLAM thread). The runtime starts it
// with a parameter set, feeds it the frames the gate keeps, and applies a new parameter set between
// two frames when the profile switcher asks for it. A pipeline describes its own parameters, so that
// profile files, the DSE and the command line can be validated against it before anything runs.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "slamadapt/base/frame.hpp"

namespace slamadapt::slam {

/// A parameter value. Integers and reals are distinct so that "iterations: 2.5" is an error.
using ParamValue = std::variant<bool, std::int64_t, double, std::string>;
/// A parameter set: name -> value. Names missing from a set keep their current (or default) value.
using ParamSet = std::map<std::string, ParamValue>;

enum class ParamType { kBool, kInt, kReal, kChoice };

/// How a change of this parameter reaches a running pipeline.
enum class ApplyMode {
  kLive,      ///< takes effect at the next frame, map kept
  kResample,  ///< the map is resampled/re-allocated at the next frame; pose kept, detail may be lost
  kReinit,    ///< the pipeline re-initialises (new map at the current pose)
};

struct ParamDescription {
  std::string name;
  ParamType type = ParamType::kReal;
  double min = 0.0;                  ///< inclusive bounds for kInt / kReal
  double max = 0.0;
  /// kChoice: the allowed strings. kInt: when not empty, the only allowed values (decimal text,
  /// e.g. {"1", "2", "4", "8"}); min/max then hold the smallest and largest of them.
  std::vector<std::string> choices;
  ParamValue default_value;
  ApplyMode apply = ApplyMode::kLive;
  std::string unit;                  ///< e.g. "m", "frames", "" for none
  std::string doc;                   ///< one line
};

/// Thrown for an unknown parameter name, a wrong type or an out-of-range value; the message names
/// the parameter and its range or choices.
class ParamError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

enum class TrackingStatus {
  kOk,        ///< tracked
  kDegraded,  ///< tracked, but with weak constraints (few inliers, high residual)
  kLost,      ///< tracking failed; the pose is the last good one (or a recovery restart happened)
};

/// Wall-clock time of each stage of one `process` call, milliseconds.
struct StageTimings {
  double preprocess_ms = 0.0;  ///< depth filtering, downsampling, pyramid, normals
  double track_ms = 0.0;       ///< pose estimation
  double integrate_ms = 0.0;   ///< map fusion
  double raycast_ms = 0.0;     ///< model prediction for the next frame
  double total_ms = 0.0;
};

/// How well one frame was tracked: the measurements behind `TrackingStatus`, for policies that
/// react to tracking health before it fails (the frame gate's closed loop). A field is NaN when
/// the pipeline does not measure it, or did not for this frame (a frame that was not tracked: the
/// first of a map, one skipped by a tracking rate, a rejected one). Test with std::isnan.
struct TrackingQuality {
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

  /// Inliers of the pose estimate / live pixels with valid depth, at the finest level, [0, 1].
  /// For ICP an inlier is a correspondence within the distance and normal thresholds; 0 when the
  /// estimator gave up before the finest level (too few correspondences).
  double inlier_fraction = kUnknown;
  /// RMS point-to-plane residual of the inliers, metres (NaN without inliers).
  double residual_m = kUnknown;
  /// Live pixels with valid depth that land on the model's surface / live pixels with valid
  /// depth, [0, 1]: how much of the view the map already explains.
  double model_coverage = kUnknown;
  /// Pixels with usable depth (valid and within the pipeline's depth range) / pixels, [0, 1].
  double valid_depth_fraction = kUnknown;
  /// Translation and rotation (degrees) from the last good pose to this frame's estimate, also
  /// when the estimate was refused as a jump (NaN when estimation failed).
  double pose_change_m = kUnknown;
  double pose_change_deg = kUnknown;
};

struct TrackResult {
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  TrackingStatus status = TrackingStatus::kOk;
  bool integrated = false;     ///< the frame was fused into the map
  bool map_restarted = false;  ///< recovery started a new map at the last good pose
  StageTimings timings;
  TrackingQuality quality;     ///< NaN fields: not measured (see TrackingQuality)
  std::string note;            ///< why degraded/lost, or why the frame was rejected
};

/// What applying a parameter set did.
struct ApplyResult {
  ApplyMode cost = ApplyMode::kLive;  ///< the most expensive mode among the changed parameters
  std::vector<std::string> changed;   ///< names whose value actually changed
};

class Pipeline {
 public:
  virtual ~Pipeline() = default;

  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual std::vector<ParamDescription> describe_params() const = 0;

  /// (Re)starts the pipeline: empty map, pose T_world_cam0 for the first frame. Throws ParamError.
  virtual void start(const ParamSet& params, const Eigen::Isometry3d& T_world_cam0) = 0;

  /// Processes one frame. Bad frames (no valid depth, a size change) are not exceptions: they come
  /// back as kLost/kDegraded with a note, and the pipeline stays usable. Worker threads a pipeline
  /// uses run on the CPUs of the thread that calls process() (its affinity when it is called).
  [[nodiscard]] virtual TrackResult process(const Frame& frame) = 0;

  /// Applies a new parameter set before the next frame. Validates all of it first (ParamError, and
  /// nothing changes, if any value is bad).
  virtual ApplyResult apply_params(const ParamSet& params) = 0;

  /// The parameter values in effect.
  [[nodiscard]] virtual ParamSet params() const = 0;

  /// Renders the predicted intensity and depth of the map at `T_world_cam` with `intrinsics`, for
  /// images of the size given by `intensity`/`depth_m` (resized by the caller). Returns the
  /// fraction of pixels with a valid prediction (0 when the pipeline has no map or cannot render).
  virtual double render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics,
                        IntensityImage& intensity, DepthImage& depth_m) const = 0;

  /// Writes the map as a PLY point cloud (or mesh). Throws std::runtime_error on I/O failure.
  virtual void export_map(const std::string& ply_path) const = 0;
};

}  // namespace slamadapt::slam
