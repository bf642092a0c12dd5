#include "slamadapt/policies/difficulty_watch.hpp"

#include <algorithm>
#include <cmath>

namespace slamadapt::policies {

bool DifficultyWatch::Window::left(double v, double limit, double& median) {
  if (reported || !std::isfinite(v)) return false;
  values[next] = v;
  next = (next + 1) % kWindowFrames;
  size = std::min(size + 1, kWindowFrames);
  if (size < kWindowFrames || !std::isfinite(limit)) return false;
  std::array<double, kWindowFrames> sorted = values;
  const auto middle = sorted.begin() + kWindowFrames / 2;
  std::nth_element(sorted.begin(), middle, sorted.end());
  if (!(*middle > limit)) return false;
  median = *middle;
  reported = true;
  return true;
}

DifficultyLeft DifficultyWatch::push(double intensity, double depth) {
  DifficultyLeft out;
  out.intensity = intensity_.left(intensity, limits_.intensity, out.intensity_median);
  out.depth = depth_.left(depth, limits_.depth, out.depth_median);
  return out;
}

}  // namespace slamadapt::policies
