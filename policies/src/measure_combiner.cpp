#include "slamadapt/policies/measure_combiner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace slamadapt::policies {

MeasureCombiner::MeasureCombiner(std::size_t count) : count_(count) {
  if (count == 0 || count > kMaxMeasures) {
    throw std::invalid_argument("MeasureCombiner: count must be in [1, 16]");
  }
  scale_.fill(std::numeric_limits<double>::quiet_NaN());
}

double MeasureCombiner::combine(std::span<const std::optional<double>> values) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (count_ == 1) return values[0].value_or(kNaN);
  double combined = kNaN;
  for (std::size_t i = 0; i < count_; ++i) {
    const std::optional<double>& v = values[i];
    const double scale = scale_[i];
    if (!v || !(scale > 0.0)) continue;
    const double r = *v / scale;
    if (!(combined >= r)) combined = r;
  }
  return combined;
}

void MeasureCombiner::learn(std::span<const std::optional<double>> values) {
  constexpr double kRate = 0.1;  // ~ the last 10 values learned
  for (std::size_t i = 0; i < count_; ++i) {
    const std::optional<double>& v = values[i];
    if (!v || !(*v > 0.0) || !std::isfinite(*v)) continue;
    double& scale = scale_[i];
    scale = std::isnan(scale) ? *v : (1.0 - kRate) * scale + kRate * *v;
  }
}

}  // namespace slamadapt::policies
