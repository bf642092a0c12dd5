// TUM RGB-D dataset format: list files and timestamp association.
//
// A TUM list file (rgb.txt, depth.txt, groundtruth.txt) has `#` comment lines, then one entry a
// line: a timestamp in seconds followed by fields (a file name, or `tx ty tz qx qy qz qw`). Fields
// are separated by spaces, tabs or commas, as TUM's tools read them.
//
// Association follows TUM's associate.py exactly: every pair (a, b) with |a - b| < max_difference
// is a candidate; candidates are taken greedily in order of increasing difference (ties by a, then
// b), each timestamp at most once; the matches are returned sorted by a. Ground truth is associated
// to frames the same way (nearest stamp, no interpolation).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace slamadapt::runtime {

struct TumListEntry {
  double t_s = 0.0;
  std::vector<std::string> fields;  ///< the tokens after the timestamp
  int line = 0;                     ///< 1-based line number in the file
};

struct TumListReadOptions {
  /// Number of fields each entry must have after the timestamp (1 for image lists, 7 for ground
  /// truth); 0 = at least one.
  int expected_fields = 0;
  /// A malformed line or a timestamp not greater than the previous one: throw SourceError (false)
  /// or skip the line and append a message to `warnings` (true).
  bool skip_bad_lines = false;
};

/// Reads a TUM list. Throws SourceError ("PATH:LINE: what is wrong") when the file cannot be read
/// or, unless skip_bad_lines, when a line is malformed or its timestamp is out of order.
[[nodiscard]] std::vector<TumListEntry> read_tum_list(const std::filesystem::path& path,
                                                      const TumListReadOptions& options,
                                                      std::vector<std::string>* warnings = nullptr);

/// Index pairs (i into `a`, j into `b`) matched by TUM's associate.py rule, sorted by a[i].
/// `a` and `b` need not be sorted. Runs in O((n + m) log(n + m) + candidates).
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> associate_timestamps(
    const std::vector<double>& a, const std::vector<double>& b, double max_difference_s);

/// Pose from TUM's `tx ty tz qx qy qz qw` (camera-to-world). The quaternion is normalised.
[[nodiscard]] Eigen::Isometry3d tum_pose(double tx, double ty, double tz, double qx, double qy,
                                         double qz, double qw);

}  // namespace slamadapt::runtime
