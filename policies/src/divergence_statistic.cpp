#include "slamadapt/policies/divergence_statistic.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace slamadapt::policies {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

const char* to_string(DivergenceStatistic statistic) {
  switch (statistic) {
    case DivergenceStatistic::kRaw: return "raw";
    case DivergenceStatistic::kWindowQuantile: return "window_quantile";
  }
  return "unknown";
}

std::optional<DivergenceStatistic> parse_divergence_statistic(std::string_view name) {
  if (name == "raw") return DivergenceStatistic::kRaw;
  if (name == "window_quantile" || name == "quantile") return DivergenceStatistic::kWindowQuantile;
  return std::nullopt;
}

const char* to_string(DivergenceStride stride) {
  switch (stride) {
    case DivergenceStride::kKept: return "kept";
    case DivergenceStride::kConsecutive: return "consecutive";
  }
  return "unknown";
}

std::optional<DivergenceStride> parse_divergence_stride(std::string_view name) {
  if (name == "kept") return DivergenceStride::kKept;
  if (name == "consecutive") return DivergenceStride::kConsecutive;
  return std::nullopt;
}

std::string StatisticSpec::problems(const std::string& prefix) const {
  std::ostringstream out;
  if (statistic != DivergenceStatistic::kRaw &&
      statistic != DivergenceStatistic::kWindowQuantile) {
    out << prefix << ".statistic: not a DivergenceStatistic\n";
  }
  if (window_frames < 1 || window_frames > kMaxStatisticWindow) {
    out << prefix << ".window_frames = " << window_frames << ": must be in [1, "
        << kMaxStatisticWindow << "]\n";
  }
  if (!(quantile > 0.0 && quantile <= 1.0)) {
    out << prefix << ".quantile = " << quantile << ": must be in (0, 1]\n";
  }
  return out.str();
}

void StatisticSpec::validate() const {
  std::string text = problems("StatisticSpec");
  if (text.empty()) return;
  text.pop_back();
  throw std::invalid_argument("invalid divergence statistic:\n" + text);
}

std::string StatisticSpec::name() const {
  if (statistic == DivergenceStatistic::kRaw) return "raw";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "q%gw%d", quantile, window_frames);
  return buffer;
}

std::optional<StatisticSpec> StatisticSpec::parse(std::string_view name) {
  StatisticSpec spec;
  if (name == "raw") {
    spec.statistic = DivergenceStatistic::kRaw;
    return spec;
  }
  if (name.size() < 4 || name[0] != 'q') return std::nullopt;
  const std::size_t w = name.find('w');
  if (w == std::string_view::npos) return std::nullopt;
  const std::string q_text(name.substr(1, w - 1));
  const std::string_view n_text = name.substr(w + 1);
  char* end = nullptr;
  spec.quantile = std::strtod(q_text.c_str(), &end);
  if (q_text.empty() || end != q_text.c_str() + q_text.size()) return std::nullopt;
  const auto [ptr, ec] = std::from_chars(n_text.data(), n_text.data() + n_text.size(),
                                         spec.window_frames);
  if (ec != std::errc() || ptr != n_text.data() + n_text.size()) return std::nullopt;
  spec.statistic = DivergenceStatistic::kWindowQuantile;
  if (!spec.problems("").empty()) return std::nullopt;
  return spec;
}

bool StatisticSpec::same_as(const StatisticSpec& other) const {
  if (statistic != other.statistic) return false;
  if (statistic == DivergenceStatistic::kRaw) return true;
  return window_frames == other.window_frames && quantile == other.quantile;
}

RunningStatistic::RunningStatistic(const StatisticSpec& spec) : spec_(spec), value_(kNaN) {
  spec_.validate();
  ring_.fill(kNaN);
}

void RunningStatistic::reset() noexcept {
  ring_.fill(kNaN);
  next_ = 0;
  size_ = 0;
  value_ = kNaN;
}

double RunningStatistic::push(double value) noexcept {
  if (spec_.statistic == DivergenceStatistic::kRaw) {
    value_ = value;
    return value_;
  }
  const auto window = static_cast<std::size_t>(spec_.window_frames);
  ring_[next_] = value;
  next_ = (next_ + 1) % window;
  size_ = std::min(size_ + 1, window);
  value_ = window_quantile();
  return value_;
}

double RunningStatistic::window_quantile() const noexcept {
  // Nearest rank over the non-NaN values of the window (+inf counts: it is a measured value).
  std::array<double, kMaxStatisticWindow> values{};
  std::size_t n = 0;
  for (std::size_t i = 0; i < size_; ++i) {
    if (!std::isnan(ring_[i])) values[n++] = ring_[i];
  }
  if (n == 0) return kNaN;
  const auto rank = static_cast<std::size_t>(std::ceil(spec_.quantile * static_cast<double>(n)));
  const std::size_t k = std::clamp<std::size_t>(rank, 1, n) - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k),
                   values.begin() + static_cast<std::ptrdiff_t>(n));
  return values[k];
}

}  // namespace slamadapt::policies
