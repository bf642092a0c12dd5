// Frame preprocessing of the built-in pipeline: downsampling, depth filtering, image pyramids,
// vertex and normal maps (internal).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "slamadapt/base/frame.hpp"
#include "tsdf_volume.hpp"

namespace slamadapt::slam::detail {

/// One level of the live frame's pyramid. Vertex/normal are in the camera frame; an invalid pixel
/// has NaN x in `vertex`.
struct LiveLevel {
  Camera cam;
  slamadapt::DepthImage depth_m;
  std::vector<float> intensity;
  std::vector<Eigen::Vector3f> vertex;
  std::vector<Eigen::Vector3f> normal;
};

/// One level of the model prediction (raycast), in the volume frame, with intensity gradients.
struct ModelLevel {
  Camera cam;
  std::vector<Eigen::Vector3f> point_vol;  ///< NaN x where invalid
  std::vector<Eigen::Vector3f> normal_vol;
  std::vector<float> intensity;  ///< NaN where invalid
  std::vector<float> grad_x;     ///< d intensity / du, NaN where not computable
  std::vector<float> grad_y;
};

/// Block-averages depth (`ratio` x `ratio`, valid samples within 5 cm of the block's first valid
/// one; values beyond `cutoff_m` or NaN count as missing) and intensity. Returns the number of
/// valid depth pixels in the output.
int downsample_frame(const slamadapt::DepthImage& depth_m, const slamadapt::IntensityImage& grey,
                     int ratio, float cutoff_m, slamadapt::DepthImage& depth_out,
                     std::vector<float>& grey_out);

/// Edge-preserving smoothing of depth (5x5, sigma 2 px in space, 4 cm in depth).
void bilateral_filter(const slamadapt::DepthImage& in, slamadapt::DepthImage& out);

/// 2x2 block average for the next pyramid level (depth as downsample_frame, intensity mean).
void pyr_down(const LiveLevel& fine, LiveLevel& coarse);

/// Vertex and normal maps of a level from its depth and camera.
void compute_vertex_normal(LiveLevel& level);

/// Model pyramid level 0 from a raycast; coarser levels by 2x2 averaging of consistent points.
void model_from_view(const ModelView& view, const Camera& cam, ModelLevel& out);
void model_pyr_down(const ModelLevel& fine, ModelLevel& coarse);
/// Central-difference intensity gradients of a model level.
void compute_gradients(ModelLevel& level);

/// Camera of a coarser level (pixel-centre exact 2x2 binning).
Camera half(const Camera& cam);

}  // namespace slamadapt::slam::detail
