#include "profile_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "slamadapt/slam/params.hpp"

namespace slamadapt::runtime::detail {
namespace {

policies::SwitchCost to_switch_cost(slam::ApplyMode m) {
  switch (m) {
    case slam::ApplyMode::kLive: return policies::SwitchCost::kLive;
    case slam::ApplyMode::kResample: return policies::SwitchCost::kResample;
    case slam::ApplyMode::kReinit: return policies::SwitchCost::kReinit;
  }
  return policies::SwitchCost::kReinit;
}

/// Bounds the switcher accepts (finite); an unbounded profile gets a bound no divergence reaches.
constexpr double kUnboundedMs = 1e9;

}  // namespace

std::vector<policies::ProfilePoint> ProfileTable::switcher_points() const {
  std::vector<policies::ProfilePoint> points(profiles.begin(), profiles.end());
  for (auto& p : points) {
    if (!std::isfinite(p.ms_bound.intensity)) p.ms_bound.intensity = kUnboundedMs;
    if (!std::isfinite(p.ms_bound.depth)) p.ms_bound.depth = kUnboundedMs;
  }
  return points;
}

ProfileTable make_profile_table(std::vector<profiles::Profile> profs,
                                const slam::Pipeline& pipeline) {
  ProfileTable t;
  const std::vector<slam::ParamDescription> descriptions = pipeline.describe_params();
  const slam::ParamSet defaults = slam::default_params(descriptions);
  if (profs.empty()) {
    profiles::Profile p;
    p.name = "default";
    p.ms_bound = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    profs.push_back(std::move(p));
    t.default_profile = true;
  }
  for (auto& p : profs) {
    if (p.name.empty()) throw std::invalid_argument("Runtime: a profile has an empty name");
    if (std::find(t.names.begin(), t.names.end(), p.name) != t.names.end()) {
      throw std::invalid_argument("Runtime: two profiles are named '" + p.name + "'");
    }
    p.params = slam::merge_params(descriptions, defaults, p.params,
                                  "profile '" + p.name + "' for " + pipeline.name());
    t.names.push_back(p.name);
  }
  t.profiles = std::move(profs);

  const std::size_t n = t.profiles.size();
  t.costs.assign(n * n, policies::SwitchCost::kLive);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      t.costs[a * n + b] = to_switch_cost(
          profiles::switch_cost(t.profiles[a].params, t.profiles[b].params, descriptions));
    }
  }
  return t;
}

}  // namespace slamadapt::runtime::detail
