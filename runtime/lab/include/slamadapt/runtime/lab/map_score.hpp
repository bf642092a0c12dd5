// How well a pipeline mapped a synthetic scene: RER and RCM (slam/map_metrics.hpp) of the
// pipeline's exported map against the exact surface the camera saw along its true trajectory.
// Shared by the active-SLAM simulator and the SLAM benchmarks.
#pragma once

#include <cstddef>
#include <vector>

#include "slamadapt/runtime/sources/synthetic.hpp"
#include "slamadapt/slam/pipeline.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::runtime {

/// Exact surface points seen from every `every`-th pose of `truth` (rendered at 160x120, noise
/// off, depth up to `max_depth_m`), thinned to one point per `spacing_m` cube: the ground truth
/// for RER and RCM.
[[nodiscard]] std::vector<Eigen::Vector3f> seen_surface(const SyntheticScene& scene,
                                                        const slam::Trajectory& truth,
                                                        int every = 5, double spacing_m = 0.01,
                                                        double max_depth_m = 4.0);

struct MapScore {
  bool measured = false;        ///< false when the map or the seen surface is empty
  std::size_t map_points = 0;   ///< points of the exported map
  std::size_t surface_points = 0;
  double rer_mean_m = 0.0;      ///< mean map-to-surface distance after ICP alignment
  double rer_rmse_m = 0.0;
  double rcm = 0.0;             ///< fraction of the seen surface within 2 cm of the map
};

/// Exports `pipeline`'s map (a temporary PLY, removed afterwards) and scores it against the
/// surface seen along `truth`. Throws what export_map or the metrics throw.
[[nodiscard]] MapScore score_map(const slam::Pipeline& pipeline, const SyntheticScene& scene,
                                 const slam::Trajectory& truth);

}  // namespace slamadapt::runtime
