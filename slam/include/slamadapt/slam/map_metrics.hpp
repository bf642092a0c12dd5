// Map metrics for scenes whose true geometry is known (synthetic scenes): reconstruction error
// (RER) and completeness (RCM).
//
// RER: the reconstructed cloud is first aligned to the ground-truth surface with ICP (PCL,
// point-to-point, starting from identity; this removes the residual drift of the trajectory, as in
// ICL-NUIM's surface-reconstruction evaluation), then for every map point the distance to the
// nearest ground-truth point is taken; RER reports their mean, median, RMSE and max.
// The ground-truth surface is given as a dense sampling of it: the distance is to the nearest
// sample, so sample the surface finer than the errors you want to resolve.
// RCM: the fraction of ground-truth points that have a map point within `threshold_m` (after the
// same alignment when one is passed).
// Points are plain Eigen vectors in metres; PCL stays inside the .cpp.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace slamadapt::slam {

using PointCloud = std::vector<Eigen::Vector3f>;

class MapMetricsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RerOptions {
  bool align_with_icp = true;             ///< false: distances of the map as it is
  double icp_max_correspondence_m = 0.05;  ///< ICP ignores pairs farther apart than this
  int icp_max_iterations = 50;
  double icp_transformation_epsilon = 1e-10;  ///< ICP stops when the update is smaller
  /// Throws MapMetricsError naming the first bad field.
  void validate() const;
};

struct RerResult {
  std::size_t points = 0;  ///< map points measured
  double mean_m = 0.0;
  double median_m = 0.0;
  double rmse_m = 0.0;
  double max_m = 0.0;
  bool icp_converged = false;  ///< false when ICP was off or did not converge
  double icp_fitness = 0.0;    ///< PCL's fitness score (mean squared distance of inlier pairs)
  Eigen::Isometry3d T_gt_map = Eigen::Isometry3d::Identity();  ///< alignment applied to the map
};

/// RER of `map` against `gt_surface`. Throws MapMetricsError when either cloud is empty or has a
/// non-finite point.
[[nodiscard]] RerResult compute_rer(const PointCloud& map, const PointCloud& gt_surface,
                                    const RerOptions& options = {});

struct RcmOptions {
  double threshold_m = 0.02;  ///< a ground-truth point is covered if a map point is this close
  /// Throws MapMetricsError when threshold_m is not > 0.
  void validate() const;
};

struct RcmResult {
  std::size_t gt_points = 0;
  std::size_t covered = 0;
  double completeness = 0.0;  ///< covered / gt_points, in [0, 1]
};

/// RCM of `map` (moved by `T_gt_map`, e.g. RerResult::T_gt_map) against `gt_surface`. Throws
/// MapMetricsError when either cloud is empty or has a non-finite point.
[[nodiscard]] RcmResult compute_rcm(const PointCloud& map, const PointCloud& gt_surface,
                                    const RcmOptions& options = {},
                                    const Eigen::Isometry3d& T_gt_map = Eigen::Isometry3d::Identity());

/// Reads the vertices of a PLY file (ASCII or binary; point cloud or mesh). Throws
/// MapMetricsError naming the file when it cannot be read or has no vertices.
[[nodiscard]] PointCloud read_ply_points(const std::string& path);

/// Writes a binary PLY point cloud. Throws MapMetricsError when the file cannot be written.
void write_ply_points(const std::string& path, const PointCloud& points);

/// RER and RCM of two PLY files (map, ground truth); RCM after RER's alignment.
struct MapMetrics {
  RerResult rer;
  RcmResult rcm;
};
[[nodiscard]] MapMetrics compute_map_metrics(const std::string& map_ply,
                                             const std::string& gt_ply,
                                             const RerOptions& rer_options = {},
                                             const RcmOptions& rcm_options = {});

}  // namespace slamadapt::slam
