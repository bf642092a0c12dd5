// Internal: the exposure-normalising map of grey levels, shared by the fast engine and the oracle
// so that both use one definition.
//
// A pixel of grey level g is taken as spread uniformly over [g - 0.5, g + 0.5]. The map
// x -> (x - mean) * gain + 127.5 sends that interval to [a, a + gain]; its mass is split over the
// output bins [j - 0.5, j + 0.5] (j = 0..255) by overlap. Mass below -0.5 goes to bin 0 and mass
// above 255.5 to bin 255, so nothing is lost. This area-preserving re-binning has no gaps for
// gain > 1 and no aliasing for gain < 1, unlike rounding each pixel to a bin.
#pragma once

#include <algorithm>
#include <cmath>

#include "slamadapt/runtime/divergence.hpp"

namespace slamadapt::runtime::detail {

/// Gain of the map for a histogram with standard deviation `std_dev`.
inline double exposure_gain(double std_dev, const DivergenceOptions& o) {
  if (o.exposure_mode == ExposureNormalisation::kMean) return 1.0;
  if (!(std_dev > 0.0)) return 1.0;
  return std::clamp(
      o.exposure_target_std / std_dev, 1.0 / o.exposure_max_gain, o.exposure_max_gain);
}

/// Adds `mass` of grey level g to `out` (256 bins).
inline void rebin_grey_level(int g, double mass, double mean, double gain, double* out) {
  const double a = (double(g) - 0.5 - mean) * gain + 127.5;
  const double b = a + gain;
  const double per_unit = mass / gain;
  if (a < -0.5) out[0] += per_unit * (std::min(b, -0.5) - a);
  if (b > 255.5) out[255] += per_unit * (b - std::max(a, 255.5));
  double x = std::max(a, -0.5);
  const double end = std::min(b, 255.5);
  if (!(x < end)) return;
  int j = std::clamp(int(std::floor(x + 0.5)), 0, 255);
  while (x < end && j <= 255) {
    const double next = std::min(end, double(j) + 0.5);
    out[j] += per_unit * (next - x);
    x = next;
    ++j;
  }
}

}  // namespace slamadapt::runtime::detail
