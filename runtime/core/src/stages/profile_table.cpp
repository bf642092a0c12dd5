#include "profile_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_set>
#include <vector>

#include "slamadapt/profiles/profile_file.hpp"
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

/// costs[a * n + b]: the apply mode of switching from profile a to b, i.e. the costliest mode of
/// the parameters whose values differ (profiles::switch_cost), for profiles whose parameter sets
/// are complete (merged with the defaults). Each parameter's values are numbered once, so the
/// n^2 pass compares integers: 4096 profiles in a fraction of a second (profiles::switch_cost
/// per pair took 32 s for 4k).
std::vector<policies::SwitchCost> switch_cost_matrix(
    const std::vector<profiles::Profile>& profs,
    const std::vector<slam::ParamDescription>& descriptions) {
  const std::size_t n = profs.size();
  const std::size_t params = descriptions.size();
  std::vector<std::uint32_t> value_id(n * params, 0);
  for (std::size_t k = 0; k < params; ++k) {
    std::vector<slam::ParamValue> values;  // distinct values of parameter k, in order of appearance
    for (std::size_t p = 0; p < n; ++p) {
      const auto it = profs[p].params.find(descriptions[k].name);
      const slam::ParamValue& v = it != profs[p].params.end() ? it->second
                                                              : descriptions[k].default_value;
      const auto found = std::find(values.begin(), values.end(), v);
      value_id[p * params + k] = static_cast<std::uint32_t>(found - values.begin());
      if (found == values.end()) values.push_back(v);
    }
  }
  std::vector<policies::SwitchCost> costs(n * n, policies::SwitchCost::kLive);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      slam::ApplyMode cost = slam::ApplyMode::kLive;
      for (std::size_t k = 0; k < params; ++k) {
        if (value_id[a * params + k] != value_id[b * params + k] &&
            static_cast<int>(descriptions[k].apply) > static_cast<int>(cost)) {
          cost = descriptions[k].apply;
        }
      }
      costs[a * n + b] = to_switch_cost(cost);
    }
  }
  return costs;
}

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
  if (profs.size() > profiles::kMaxProfiles) {
    throw std::invalid_argument("Runtime: " + std::to_string(profs.size()) +
                                " profiles; at most " + std::to_string(profiles::kMaxProfiles) +
                                " are supported (profiles::kMaxProfiles)");
  }
  std::unordered_set<std::string> seen;
  for (auto& p : profs) {
    if (p.name.empty()) throw std::invalid_argument("Runtime: a profile has an empty name");
    if (!seen.insert(p.name).second) {
      throw std::invalid_argument("Runtime: two profiles are named '" + p.name + "'");
    }
    p.params = slam::merge_params(descriptions, defaults, p.params,
                                  "profile '" + p.name + "' for " + pipeline.name());
    t.names.push_back(p.name);
  }
  t.profiles = std::move(profs);

  t.costs = switch_cost_matrix(t.profiles, descriptions);
  return t;
}

}  // namespace slamadapt::runtime::detail
