// Dataset difficulty: statistics of information divergence over a sequence (the paper's Table I:
// max, mean, variance), plus percentiles, for every divergence measure, between consecutive frames
// and between frames k apart (frame skips). What `slamadapt difficulty SOURCE` prints.
//
// For skip k the pairs are (frame t, reference frame t - k) for every t >= k; skip 1 is the
// consecutive-frame divergence of Table I. A pair whose divergence cannot be computed (see
// DivergenceStatus) is counted in `invalid_pairs`; a depth divergence without enough normals in
// either frame is counted in `no_depth_pairs` and left out of the depth statistics (no evidence
// either way). Statistics follow dse_stats.hpp (population variance, linear-interpolation
// percentiles), in each measure's units. Runs on the calling thread. Docs: docs/difficulty.md.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "slamadapt/profiles/dse_stats.hpp"
#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

struct DifficultyOptions {
  /// Frame skips k (pairs t, t - k); each >= 1, unique. Default: 1, 2, 4, 8.
  std::vector<int> skips{1, 2, 4, 8};
  /// Divergence engine options; by default every measure the engine has.
  DivergenceOptions divergence = all_measures();
  /// Stop after this many frames (all when unset); > 0.
  std::optional<std::int64_t> max_frames;

  [[nodiscard]] static DivergenceOptions all_measures();
  /// Throws std::invalid_argument naming the field and the rule.
  void validate() const;
};

struct DifficultyRow {
  Measure measure = Measure::kIntensityKl;
  int skip = 1;
  profiles::SeriesStats stats;
  std::int64_t no_depth_pairs = 0;  ///< depth only: pairs without enough normals
};

struct DifficultyReport {
  std::string source;                 ///< the source string
  std::string description;            ///< SourceInfo::description
  std::int64_t frames = 0;            ///< frames used
  std::int64_t skipped_frames = 0;    ///< frames the source skipped as bad
  std::int64_t invalid_pairs = 0;     ///< pairs whose divergence failed
  std::vector<DifficultyRow> rows;    ///< measure-major, then by skip
};

/// Reads `source` to its end (or max_frames) and computes the statistics. Throws
/// std::runtime_error when the source fails for good or yields fewer than two frames.
[[nodiscard]] DifficultyReport compute_difficulty(FrameSource& source, const std::string& uri,
                                                  const DifficultyOptions& options = {});

/// What a profile file records of its recording (profiles::DifficultyInfo): the consecutive-frame
/// row (skip 1) of `intensity` and depth_kl, read from `source` to its end (or max_frames). Throws
/// as compute_difficulty does.
[[nodiscard]] profiles::DifficultyInfo recording_difficulty(
    FrameSource& source, const std::string& uri, Measure intensity,
    std::optional<std::int64_t> max_frames = std::nullopt);

/// A fixed-width text table, one row per (measure, skip).
[[nodiscard]] std::string format_difficulty_table(const DifficultyReport& report);
/// CSV with a header: measure,skip,count,max,mean,variance,p50,p95,p99,no_depth_pairs.
[[nodiscard]] std::string format_difficulty_csv(const DifficultyReport& report);
/// JSON object {source, description, frames, skipped_frames, invalid_pairs, rows: [...]}.
[[nodiscard]] std::string format_difficulty_json(const DifficultyReport& report);

}  // namespace slamadapt::runtime
