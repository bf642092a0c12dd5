// RER / RCM with PCL (ICP for the alignment, a k-d tree for nearest distances).
#include "slamadapt/slam/map_metrics.hpp"

#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace slamadapt::slam {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr to_pcl(const PointCloud& points, const char* what) {
  if (points.empty()) throw MapMetricsError(std::string(what) + " cloud is empty");
  auto cloud = std::make_shared<Cloud>();
  cloud->reserve(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Eigen::Vector3f& p = points[k];
    if (!p.allFinite()) {
      throw MapMetricsError(std::string(what) + " cloud: point " + std::to_string(k) +
                            " is not finite");
    }
    cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  return cloud;
}

/// Distance of every point of `query` to its nearest neighbour in `tree`.
std::vector<double> nearest_distances(const pcl::KdTreeFLANN<pcl::PointXYZ>& tree,
                                      const Cloud& query) {
  std::vector<double> out;
  out.reserve(query.size());
  std::vector<int> index(1);
  std::vector<float> squared(1);
  for (const pcl::PointXYZ& p : query) {
    if (tree.nearestKSearch(p, 1, index, squared) == 1) out.push_back(std::sqrt(double(squared[0])));
  }
  return out;
}

}  // namespace

void RerOptions::validate() const {
  if (!(icp_max_correspondence_m > 0.0) || !std::isfinite(icp_max_correspondence_m)) {
    throw MapMetricsError("RerOptions::icp_max_correspondence_m must be > 0");
  }
  if (icp_max_iterations < 1) throw MapMetricsError("RerOptions::icp_max_iterations must be >= 1");
  if (!(icp_transformation_epsilon >= 0.0)) {
    throw MapMetricsError("RerOptions::icp_transformation_epsilon must be >= 0");
  }
}

void RcmOptions::validate() const {
  if (!(threshold_m > 0.0) || !std::isfinite(threshold_m)) {
    throw MapMetricsError("RcmOptions::threshold_m must be > 0 (got " + std::to_string(threshold_m) +
                          ")");
  }
}

RerResult compute_rer(const PointCloud& map, const PointCloud& gt_surface,
                      const RerOptions& options) {
  options.validate();
  const Cloud::Ptr source = to_pcl(map, "map");
  const Cloud::Ptr target = to_pcl(gt_surface, "ground-truth");
  RerResult result;
  Cloud::Ptr aligned = source;
  if (options.align_with_icp) {
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputSource(source);
    icp.setInputTarget(target);
    icp.setMaxCorrespondenceDistance(options.icp_max_correspondence_m);
    icp.setMaximumIterations(options.icp_max_iterations);
    icp.setTransformationEpsilon(options.icp_transformation_epsilon);
    aligned = std::make_shared<Cloud>();
    icp.align(*aligned);
    result.icp_converged = icp.hasConverged();
    result.icp_fitness = icp.getFitnessScore(options.icp_max_correspondence_m);
    if (result.icp_converged) {
      result.T_gt_map.matrix() = icp.getFinalTransformation().cast<double>();
    } else {
      aligned = source;  // an unconverged ICP must not make the figure look better or worse
    }
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(target);
  std::vector<double> d = nearest_distances(tree, *aligned);
  result.points = d.size();
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const double x : d) {
    sum += x;
    sum_sq += x * x;
    result.max_m = std::max(result.max_m, x);
  }
  result.mean_m = sum / double(d.size());
  result.rmse_m = std::sqrt(sum_sq / double(d.size()));
  const std::size_t n = d.size();
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(n / 2), d.end());
  const double upper = d[n / 2];
  result.median_m =
      n % 2 == 1 ? upper
                 : 0.5 * (upper + *std::max_element(d.begin(), d.begin() + std::ptrdiff_t(n / 2)));
  return result;
}

RcmResult compute_rcm(const PointCloud& map, const PointCloud& gt_surface,
                      const RcmOptions& options, const Eigen::Isometry3d& T_gt_map) {
  options.validate();
  PointCloud moved;
  moved.reserve(map.size());
  const Eigen::Isometry3f T = T_gt_map.cast<float>();
  for (const Eigen::Vector3f& p : map) moved.push_back(T * p);
  const Cloud::Ptr map_cloud = to_pcl(moved, "map");
  const Cloud::Ptr gt_cloud = to_pcl(gt_surface, "ground-truth");
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(map_cloud);
  RcmResult result;
  result.gt_points = gt_cloud->size();
  for (const double d : nearest_distances(tree, *gt_cloud)) {
    if (d <= options.threshold_m) ++result.covered;
  }
  result.completeness = double(result.covered) / double(result.gt_points);
  return result;
}

PointCloud read_ply_points(const std::string& path) {
  if (!std::filesystem::exists(path)) throw MapMetricsError(path + ": PLY file not found");
  Cloud cloud;
  pcl::PLYReader reader;
  if (reader.read(path, cloud) != 0) throw MapMetricsError(path + ": not a readable PLY file");
  if (cloud.empty()) throw MapMetricsError(path + ": PLY file has no vertices");
  PointCloud out;
  out.reserve(cloud.size());
  for (const pcl::PointXYZ& p : cloud) out.emplace_back(p.x, p.y, p.z);
  return out;
}

void write_ply_points(const std::string& path, const PointCloud& points) {
  Cloud cloud;
  cloud.reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::PLYWriter writer;
  if (points.empty() || writer.write(path, cloud, /*binary=*/true, /*use_camera=*/false) != 0) {
    throw MapMetricsError(path + ": cannot write PLY" + (points.empty() ? " (no points)" : ""));
  }
}

MapMetrics compute_map_metrics(const std::string& map_ply, const std::string& gt_ply,
                               const RerOptions& rer_options, const RcmOptions& rcm_options) {
  const PointCloud map = read_ply_points(map_ply);
  const PointCloud gt = read_ply_points(gt_ply);
  MapMetrics out;
  out.rer = compute_rer(map, gt, rer_options);
  out.rcm = compute_rcm(map, gt, rcm_options, out.rer.T_gt_map);
  return out;
}

}  // namespace slamadapt::slam
