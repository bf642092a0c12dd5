// What the built-in pipeline hands out of its map (internal): a raycast view as images, and the
// surface as a binary PLY point cloud.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <string>

#include "slamadapt/base/frame.hpp"
#include "tsdf_volume.hpp"

namespace slamadapt::slam::detail {

/// Sizes both images to w x h and sets every pixel to 0 (no surface).
void clear_images(int w, int h, IntensityImage& intensity, DepthImage& depth_m);

/// Copies the pixels of `view` that hit a surface (depth > 0) into images of the view's size,
/// intensity rounded and clamped to 0..255; other pixels are left as they are. Returns how many
/// pixels it copied.
std::size_t copy_view(const ModelView& view, IntensityImage& intensity, DepthImage& depth_m);

/// Writes the zero crossings of `volume` (none when it is null) as a binary little-endian PLY of
/// points, normals and grey colour, in the world frame given by `T_world_vol`. Throws
/// std::runtime_error naming `ply_path` when it cannot be opened or written.
void write_map_ply(const std::string& ply_path, const TsdfVolume* volume,
                   const Eigen::Isometry3d& T_world_vol);

}  // namespace slamadapt::slam::detail
