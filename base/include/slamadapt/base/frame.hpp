// Frame types shared by every part of slamadapt: images, camera intrinsics, RGB-D frames.
//
// An RGB-D frame is: a timestamp in seconds on the source's clock, an 8-bit intensity image
// (grey, ITU-R BT.601 weights as OpenCV's COLOR_RGB2GRAY), optionally the colour image, a depth
// image in metres (float; 0 or NaN = no measurement) registered to the colour camera, the pinhole
// intrinsics, and optionally the ground-truth pose T_world_cam (camera-to-world).
//
// These are plain value types (no OpenCV) so that the SLAM interface, the policies and user code can
// take them without pulling in a vision library. Images own contiguous row-major storage with no
// padding (stride == width); reuse a Frame to avoid reallocating on the frame path.
#pragma once

#include <Eigen/Geometry>
#include <cassert>
#include <cstdint>
#include <optional>
#include <vector>

namespace slamadapt {

/// Row-major image of `T` with no row padding. An empty image has width == height == 0.
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> pixels;  ///< size() == width * height

  Image() = default;
  Image(int w, int h, T fill = T{}) : width(w), height(h), pixels(size_t(w) * size_t(h), fill) {}

  /// Resizes without shrinking capacity, so a reused image does not allocate in the steady state.
  void resize(int w, int h) {
    width = w;
    height = h;
    pixels.resize(size_t(w) * size_t(h));
  }
  [[nodiscard]] bool empty() const { return width == 0 || height == 0; }
  [[nodiscard]] size_t size() const { return pixels.size(); }
  T& operator()(int x, int y) {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return pixels[size_t(y) * size_t(width) + size_t(x)];
  }
  const T& operator()(int x, int y) const {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return pixels[size_t(y) * size_t(width) + size_t(x)];
  }
  T* row(int y) { return pixels.data() + size_t(y) * size_t(width); }
  const T* row(int y) const { return pixels.data() + size_t(y) * size_t(width); }
  T* data() { return pixels.data(); }
  const T* data() const { return pixels.data(); }
};

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
};

using IntensityImage = Image<std::uint8_t>;  ///< 8-bit grey
using ColourImage = Image<Rgb8>;             ///< 8-bit RGB
using DepthImage = Image<float>;             ///< metres; 0 or NaN = no measurement

/// Pinhole intrinsics in pixels for the image size the frame has. Depth is registered to colour.
/// Pixel (u, v) with depth z back-projects to ((u - cx) z / fx, (v - cy) z / fy, z).
struct Intrinsics {
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;

  /// Intrinsics for an image scaled by `s` (e.g. 0.5 for 640x480 -> 320x240), pixel-centre exact.
  [[nodiscard]] Intrinsics scaled(double s) const {
    return {fx * s, fy * s, (cx + 0.5) * s - 0.5, (cy + 0.5) * s - 0.5};
  }
};

/// True where the depth value is a measurement (finite and > 0).
inline bool valid_depth(float depth_m) { return depth_m > 0.0f && depth_m < 1e30f; }

struct Frame {
  double t_s = 0.0;            ///< timestamp, seconds, source clock
  std::int64_t index = -1;     ///< position in the source's stream (0-based), -1 if unknown
  IntensityImage intensity;    ///< always present
  ColourImage colour;          ///< optional (empty when the source has no colour)
  DepthImage depth_m;          ///< same size as intensity
  Intrinsics intrinsics;
  std::optional<Eigen::Isometry3d> T_world_cam_gt;  ///< ground truth, when the source has it

  [[nodiscard]] int width() const { return intensity.width; }
  [[nodiscard]] int height() const { return intensity.height; }
};

}  // namespace slamadapt
