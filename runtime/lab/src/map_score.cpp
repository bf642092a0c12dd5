#include "slamadapt/runtime/lab/map_score.hpp"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_set>

#include "slamadapt/slam/map_metrics.hpp"

namespace slamadapt::runtime {

std::vector<Eigen::Vector3f> seen_surface(const SyntheticScene& scene,
                                          const slam::Trajectory& truth, int every,
                                          double spacing_m, double max_depth_m) {
  RenderOptions ro;
  ro.width = 160;
  ro.height = 120;
  ro.colour = false;
  ro.noise = false;
  const Intrinsics k = Intrinsics{}.scaled(160.0 / 640.0);
  Frame f;
  std::vector<Eigen::Vector3f> cloud;
  std::unordered_set<std::int64_t> taken;
  for (std::size_t i = 0; i < truth.size(); i += std::size_t(std::max(every, 1))) {
    const Eigen::Isometry3d T = truth[i].T_world_cam();
    scene.render(T, k, f, ro);
    for (int y = 0; y < f.height(); ++y) {
      for (int x = 0; x < f.width(); ++x) {
        const float z = f.depth_m(x, y);
        if (!valid_depth(z) || z > max_depth_m) continue;
        const Eigen::Vector3d p =
            T * Eigen::Vector3d((x - k.cx) * z / k.fx, (y - k.cy) * z / k.fy, z);
        const auto q = [&](double v) {
          return std::int64_t(std::floor(v / spacing_m)) & 0x1fffff;
        };
        const std::int64_t key = (q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z());
        if (taken.insert(key).second) cloud.push_back(p.cast<float>());
      }
    }
  }
  return cloud;
}

MapScore score_map(const slam::Pipeline& pipeline, const SyntheticScene& scene,
                   const slam::Trajectory& truth) {
  static std::atomic<int> counter{0};  // unique temporary names within this process
  const std::string ply = (std::filesystem::temp_directory_path() /
                           ("slamadapt_map_" + std::to_string(::getpid()) + "_" +
                            std::to_string(counter++) + ".ply"))
                              .string();
  pipeline.export_map(ply);
  const slam::PointCloud map = slam::read_ply_points(ply);
  std::filesystem::remove(ply);
  const slam::PointCloud gt = seen_surface(scene, truth);
  MapScore score;
  score.map_points = map.size();
  score.surface_points = gt.size();
  if (map.empty() || gt.empty()) return score;
  const slam::RerResult rer = slam::compute_rer(map, gt);
  const slam::RcmResult rcm = slam::compute_rcm(map, gt, {}, rer.T_gt_map);
  score.rer_mean_m = rer.mean_m;
  score.rer_rmse_m = rer.rmse_m;
  score.rcm = rcm.completeness;
  score.measured = true;
  return score;
}

}  // namespace slamadapt::runtime
