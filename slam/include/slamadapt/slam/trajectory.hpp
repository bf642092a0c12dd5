// TUM-format trajectories: read, write, and the pose type the metrics work on.
//
// A TUM trajectory file has one pose per line, `timestamp tx ty tz qx qy qz qw` (seconds, metres,
// unit quaternion of the camera-to-world rotation), separated by spaces (TUM's tools also accept
// commas and tabs, and so does this reader). Lines starting with '#' and blank lines are comments.
// The reader is strict where TUM's tools are silent: a line with the wrong number of fields, a field
// that is not a number, or a non-finite value is an error naming the file, the line and the field.
// Quaternions are kept as written (not normalised) so that the metrics can treat them exactly as
// TUM's evaluate_*.py do (an all-zero quaternion marks a pose without orientation).
#pragma once

#include <Eigen/Geometry>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace slamadapt::slam {

/// Thrown for an unreadable or malformed trajectory file; the message names file and line.
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One stamped camera-to-world pose as a TUM line holds it.
struct StampedPose {
  double t_s = 0.0;                                            ///< timestamp, seconds
  Eigen::Vector3d t_world_cam = Eigen::Vector3d::Zero();       ///< position, metres
  Eigen::Quaterniond q_world_cam = Eigen::Quaterniond::Identity();  ///< as read, not normalised

  /// True unless the quaternion is all zero (TUM's evaluate_rpe.py skips such poses).
  [[nodiscard]] bool has_orientation() const { return q_world_cam.coeffs().squaredNorm() > 0.0; }

  /// The pose as a rigid transform (quaternion normalised; identity rotation if it is all zero).
  [[nodiscard]] Eigen::Isometry3d T_world_cam() const;

  [[nodiscard]] static StampedPose from_isometry(double t_s, const Eigen::Isometry3d& T_world_cam);
};

/// Poses in file order (TUM files are sorted by time, but the metrics do not rely on it).
using Trajectory = std::vector<StampedPose>;

/// Parses TUM text; `source_name` is used in error messages ("<source_name>:<line>: ...").
[[nodiscard]] Trajectory parse_tum_trajectory(std::istream& in, const std::string& source_name);

/// Reads a TUM trajectory file. Throws TrajectoryError (missing file, malformed line).
[[nodiscard]] Trajectory read_tum_trajectory(const std::string& path);

/// Writes `trajectory` in TUM format (timestamps with 6 decimals as TUM's files have them, positions
/// and quaternions with 9 significant digits), after an optional '#' comment line. Throws
/// TrajectoryError when the file cannot be written.
void write_tum_trajectory(const std::string& path, const Trajectory& trajectory,
                          const std::string& comment = {});

/// Streams `trajectory` in TUM format (same layout as write_tum_trajectory).
void write_tum_trajectory(std::ostream& out, const Trajectory& trajectory,
                          const std::string& comment = {});

}  // namespace slamadapt::slam
