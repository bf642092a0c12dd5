// From DSE results to a profile file (profile_file.hpp) and to the numbers docs/dse.md reports:
// the non-dominated front with the MS bound each point was measured at, hypervolume for comparing
// samplers, and the rank correlation between divergence statistics and ATE.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles {

/// The profile-file metric name of an objective ("ate_m", "time_per_frame_ms", "memory_mb",
/// "energy_j_per_frame").
[[nodiscard]] std::string objective_metric(Objective objective);

struct FrontOptions {
  std::string pipeline;                   ///< Pipeline::name()
  std::vector<Objective> objectives{Objective::kAte, Objective::kTime};
  /// Divergence measures (results-file names) and statistic the MS bounds are taken from.
  std::string intensity_measure = "intensity_kl";
  std::string depth_measure = "depth_kl";
  std::string statistic = "max";          ///< max | mean | p50 | p95 | p99
  Provenance provenance;
  /// Throws DseError for an unknown statistic or an empty pipeline name.
  void validate() const;
};

/// The non-dominated successful records as a profile file: one profile per front member (ordered
/// by time per frame, fastest first), named "dse<id>-k<keep_every>", with its full parameter set,
/// its MS bound (the chosen statistic of the stream it got) and all its metrics. Throws DseError
/// when no record succeeded.
[[nodiscard]] ProfileFile front_profile_file(std::span<const SampleRecord> records,
                                             const FrontOptions& options);

/// A reference point and per-objective scale for comparing hypervolumes of several runs: objectives
/// are normalised to [0, 1] by the min and max over all given runs' successful records, and the
/// reference is 1.1 in every normalised coordinate.
struct HypervolumeFrame {
  std::vector<double> min;
  std::vector<double> max;
};
[[nodiscard]] HypervolumeFrame hypervolume_frame(
    const std::vector<std::span<const SampleRecord>>& runs, std::span<const Objective> objectives);
/// Normalised hypervolume of one run's successful records (the first `first_n` by id; all when
/// first_n < 0), in the frame.
[[nodiscard]] double normalised_hypervolume(std::span<const SampleRecord> records,
                                            std::span<const Objective> objectives,
                                            const HypervolumeFrame& frame,
                                            std::ptrdiff_t first_n = -1);

/// Spearman correlation between a divergence statistic of the stream and ATE over the successful
/// records `records[i]` (i in `which`; all when empty).
[[nodiscard]] double ate_rank_correlation(std::span<const SampleRecord> records,
                                          const std::string& measure,
                                          const std::string& statistic,
                                          std::span<const std::size_t> which = {});

}  // namespace slamadapt::profiles
