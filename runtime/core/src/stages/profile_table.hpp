// Internal: the run's profiles as every stage reads them (immutable once the runtime is built):
// each profile's full parameter set, the names, and the cost of switching between any two.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::runtime::detail {

struct ProfileTable {
  std::vector<profiles::Profile> profiles;  ///< params merged with the pipeline's defaults
  std::vector<std::string> names;           ///< indexed like profiles
  bool default_profile = false;             ///< none was given: "default", no bound
  std::vector<policies::SwitchCost> costs;  ///< n x n, row = from, column = to

  [[nodiscard]] std::size_t size() const { return profiles.size(); }
  /// The switcher's view: the profiles with finite bounds (an unbounded one gets a bound no
  /// divergence reaches).
  [[nodiscard]] std::vector<policies::ProfilePoint> switcher_points() const;
};

/// Validates names (non-empty, unique) and parameters against `pipeline` (slam::ParamError /
/// std::invalid_argument). A switch applies a profile's whole parameter set, so parameters a
/// profile does not name return to the pipeline's defaults instead of keeping the previous
/// profile's.
[[nodiscard]] ProfileTable make_profile_table(std::vector<profiles::Profile> profiles,
                                              const slam::Pipeline& pipeline);

}  // namespace slamadapt::runtime::detail
