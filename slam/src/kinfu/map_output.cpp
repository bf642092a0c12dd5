// The built-in pipeline's map handed out: a raycast view copied into images, the TSDF zero
// crossings written as a binary PLY point cloud.
#include "map_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace slamadapt::slam::detail {

void clear_images(int w, int h, IntensityImage& intensity, DepthImage& depth_m) {
  intensity.resize(w, h);
  depth_m.resize(w, h);
  std::fill(intensity.pixels.begin(), intensity.pixels.end(), std::uint8_t{0});
  std::fill(depth_m.pixels.begin(), depth_m.pixels.end(), 0.0f);
}

std::size_t copy_view(const ModelView& view, IntensityImage& intensity, DepthImage& depth_m) {
  std::size_t valid = 0;
  for (std::size_t i = 0; i < view.depth_m.size(); ++i) {
    const float d = view.depth_m[i];
    if (!(d > 0.0f)) continue;
    depth_m.pixels[i] = d;
    intensity.pixels[i] = std::uint8_t(std::lround(std::clamp(view.intensity[i], 0.0f, 255.0f)));
    ++valid;
  }
  return valid;
}

void write_map_ply(const std::string& ply_path, const TsdfVolume* volume,
                   const Eigen::Isometry3d& T_world_vol) {
  std::vector<Eigen::Vector3f> points, normals;
  std::vector<std::uint8_t> grey;
  if (volume != nullptr) volume->extract_surface(points, grey, normals);
  std::ofstream out(ply_path, std::ios::binary);
  if (!out) throw std::runtime_error("export_map: cannot open '" + ply_path + "' for writing");
  out << "ply\nformat binary_little_endian 1.0\ncomment slamadapt kinfu TSDF zero crossings\n"
      << "element vertex " << points.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float nx\nproperty float ny\nproperty float nz\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  const Eigen::Isometry3f T = T_world_vol.cast<float>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f p = T * points[i];
    const Eigen::Vector3f n = T.linear() * normals[i];
    const float xyz[6] = {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()};
    out.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
    const std::uint8_t rgb[3] = {grey[i], grey[i], grey[i]};
    out.write(reinterpret_cast<const char*>(rgb), sizeof(rgb));
  }
  if (!out) throw std::runtime_error("export_map: write to '" + ply_path + "' failed");
}

}  // namespace slamadapt::slam::detail
