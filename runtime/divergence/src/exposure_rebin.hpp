// Internal: the exposure-normalising map of grey levels, shared by the fast engine and the oracle
// so that both use one definition.
//
// A pixel of grey level g is taken as spread uniformly over [g - 0.5, g + 0.5]. The map
// x -> (x - mean) * gain + 127.5 sends that interval to [a, a + gain]; its mass is split over the
// output bins (exposure_bins equal bins over [-0.5, 255.5]) by overlap. Mass below -0.5 goes to the
// first bin and mass above 255.5 to the last, so nothing is lost. This area-preserving re-binning
// has no gaps for gain > 1 and no aliasing for gain < 1, unlike rounding each pixel to a bin.
#pragma once

#include <algorithm>
#include <cmath>

#include "slamadapt/runtime/divergence/divergence.hpp"

namespace slamadapt::runtime::detail {

/// Gain of the map for a histogram with standard deviation `std_dev`.
inline double exposure_gain(double std_dev, const DivergenceOptions& o) {
  if (o.exposure_mode == ExposureNormalisation::kMean) return 1.0;
  if (!(std_dev > 0.0)) return 1.0;
  return std::clamp(
      o.exposure_target_std / std_dev, 1.0 / o.exposure_max_gain, o.exposure_max_gain);
}

/// Adds `mass` of grey level g to `out` (`bins` bins of equal width over [-0.5, 255.5]).
inline void rebin_grey_level(int g, double mass, double mean, double gain, int bins, double* out) {
  // Output coordinate in bin units: y = (x' + 0.5) * bins / 256, bin j covers [j, j + 1).
  const double to_bins = bins / 256.0;
  const double a = ((double(g) - 0.5 - mean) * gain + 128.0) * to_bins;
  const double b = a + gain * to_bins;
  const double top = double(bins);
  const double per_unit = mass / (b - a);
  if (a < 0.0) out[0] += per_unit * (std::min(b, 0.0) - a);
  if (b > top) out[bins - 1] += per_unit * (b - std::max(a, top));
  double y = std::max(a, 0.0);
  const double end = std::min(b, top);
  if (!(y < end)) return;
  int j = std::clamp(int(std::floor(y)), 0, bins - 1);
  while (y < end && j < bins) {
    const double next = std::min(end, double(j + 1));
    out[j] += per_unit * (next - y);
    y = next;
    ++j;
  }
}

}  // namespace slamadapt::runtime::detail
