// Design space exploration (DSE): the parameter space, the samplers, the objectives and the
// results of each sample — everything of the DSE that does not need frames, SLAM or threads (the
// execution lives in runtime/, see slamadapt/runtime/lab/dse_runner.hpp).
//
// A parameter-space file (YAML) says which parameters of a SLAM pipeline are explored and over
// what, which are held fixed, and at which frame-drop rates the stream is fed:
//
//     format: slamadapt-space/1          # required
//     pipeline: kinfu                    # optional; checked against the pipeline when given
//     params:
//       icp_iterations: {min: 2, max: 10}             # int or real range, inclusive
//       truncation_m: {min: 0.01, max: 0.1, scale: log}
//       volume_resolution: {choices: [64, 128, 256]}   # any type, incl. bool and choice
//     fixed:
//       depth_cutoff_m: 4.0
//     keep_every: [1, 2, 3, 4]           # frame-drop rates: SLAM gets one frame in k
//                                        # (drop rate 1 - 1/k); default [1]
//     gate: budget:photometric           # optional: the runtime's budget gate at keep fraction
//                                        # 1/k picks the frames (default fixed: 0, k, 2k, ...)
//
// Every parameter is checked against the pipeline's own describe_params(): its name, its type,
// its legal range or choices. Every problem of a file is reported at once (file:line: key: rule).
//
// Samples are numbered by a global id. Ids 0..K-1 are the pipeline's default configuration at
// each of the K drop rates (the anchor of figures 3 and 6); later ids come from the sampler. With
// `--shard i/n` a shard runs the ids with id % n == i, so that shards never overlap and merge by
// concatenation.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/policies/divergence_statistic.hpp"
#include "slamadapt/profiles/dse_stats.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::profiles {

/// Bad DSE input (space file, options, results file). The message lists every problem found,
/// one per line, each naming the file, line and key where there is one.
class DseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One explored parameter.
struct ParamDim {
  enum class Kind { kRange, kChoices };
  std::string name;
  slam::ParamType type = slam::ParamType::kReal;  ///< the pipeline's type for this parameter
  Kind kind = Kind::kRange;
  double min = 0.0;        ///< kRange: inclusive bounds (integers for kInt)
  double max = 0.0;
  bool log_scale = false;  ///< kRange: sample uniformly in log(value); needs min > 0
  std::vector<slam::ParamValue> choices;  ///< kChoices: at least one
  int line = 0;            ///< 1-based line in the space file (0 if not from a file)
};

struct ParamSpace {
  std::string file;                  ///< where it came from, for messages and provenance
  std::string pipeline;              ///< the pipeline named in the file ("" when not given)
  std::vector<ParamDim> dims;        ///< explored parameters, in file order
  slam::ParamSet fixed;              ///< held fixed in every sample (overrides defaults)
  std::vector<int> keep_every{1};    ///< frame-drop rates: one frame in k is kept; unique, >= 1
  /// `gate:` empty ("fixed", the default): SLAM gets frames 0, k, 2k, ... A budget gate spec
  /// ("budget", "budget:photometric", as `slamadapt run --gate`): the runtime's gate at keep
  /// fraction 1/k decides which frames SLAM gets (the gate in the loop; runtime/lab/dse_runner.hpp).
  std::string gate;
  std::vector<slam::ParamDescription> descriptions;  ///< the pipeline's, as validated against
};

/// Parses and validates a space file's text against the pipeline's parameter descriptions.
/// `pipeline_name` is checked against the file's `pipeline:` key when that key is present.
/// Throws DseError listing every problem.
[[nodiscard]] ParamSpace parse_param_space(std::string_view yaml_text, const std::string& file,
                                           const std::vector<slam::ParamDescription>& descriptions,
                                           const std::string& pipeline_name = "");
/// Reads `path` (DseError if unreadable) and parses it as above.
[[nodiscard]] ParamSpace load_param_space(const std::filesystem::path& path,
                                          const std::vector<slam::ParamDescription>& descriptions,
                                          const std::string& pipeline_name = "");

/// The pipeline's default parameter set (every described parameter at its default).
[[nodiscard]] slam::ParamSet default_params(const std::vector<slam::ParamDescription>& descs);

/// Text of a parameter value as written in CSV and on the command line ("true", "3", "0.05").
[[nodiscard]] std::string format_value(const slam::ParamValue& value);
/// Parses `text` as a value of the described parameter's type; throws DseError naming it.
[[nodiscard]] slam::ParamValue parse_value(std::string_view text,
                                           const slam::ParamDescription& description);

/// One point of the design space.
struct SamplePoint {
  std::int64_t id = -1;
  std::string origin;       ///< "default", "random" or "refine"
  int keep_every = 1;       ///< SLAM gets one frame in keep_every
  slam::ParamSet params;    ///< the complete set: defaults, then fixed, then sampled values
};

/// One short window of a sample's run (window bounds, docs/dse.md "Bounds from windows"): the
/// input frames with stream time in [t_begin_s, t_begin_s + window length).
struct WindowRecord {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double t_begin_s = kNaN;   ///< stream time where the window starts
  std::int64_t frames_in = 0;  ///< input frames in it
  std::int64_t kept = 0;       ///< of those, frames SLAM got
  std::int64_t lost = 0;       ///< of those, frames SLAM reported lost (or failed)
  /// Relative pose error of the window: the estimated motion from its first to its last kept frame
  /// with ground truth against the true one, translation (m) and rotation (deg); NaN with fewer
  /// than 2 such frames.
  double rpe_m = kNaN;
  double rpe_deg = kNaN;
  /// Per window_statistic_key(measure, stride, statistic) (statistic: one of
  /// window_statistic_candidates()): the largest value the run-time statistic took at the
  /// window's kept frames (NaN when it took none), fed with every kept frame's divergence at that
  /// stride (against the previous kept frame, or the previous input frame) from the start of the
  /// run: what the switcher would have seen.
  std::map<std::string, double> statistic;
};

/// "intensity_kl/q0.75w5" (stride kept) or "intensity_kl@consecutive/q0.75w5".
[[nodiscard]] std::string window_statistic_key(const std::string& measure,
                                               policies::DivergenceStride stride,
                                               const policies::StatisticSpec& spec);
/// The strides recorded per window: kept, consecutive.
[[nodiscard]] const std::vector<policies::DivergenceStride>& window_strides();

/// The statistics recorded per window (for the rank-correlation table and for bounds in any of
/// them): raw, and window quantiles q0.5/q0.75/q1 of 3, 5 and 9 kept frames.
[[nodiscard]] const std::vector<policies::StatisticSpec>& window_statistic_candidates();

/// What one sample measured. Failed samples keep their point and the reason; their metrics are NaN.
struct SampleRecord {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  SamplePoint point;
  bool ok = false;
  std::string error;                      ///< why the sample failed ("" when ok)
  double ate_m = kNaN;                    ///< ATE RMSE over the frames SLAM got (rigid alignment)
  /// Mean time of Pipeline::process per frame SLAM got, by the run's clock: CPU time of the
  /// process (default; robust on a shared machine) or wall time (see runtime::SampleRunOptions).
  double time_per_frame_ms = kNaN;
  double time_per_input_frame_ms = kNaN;  ///< total SLAM time (same clock) / frames of the stream
  double wall_per_frame_ms = kNaN;        ///< mean wall time of Pipeline::process per frame got
  double memory_mb = kNaN;                ///< peak resident memory above the pre-run level, MiB
  double cpu_s = kNaN;                    ///< CPU time (user + system, all threads) of the run
  double energy_j_per_frame = kNaN;      ///< modelled: cpu_s x power / frames of the stream, J
  std::int64_t frames_in = 0;             ///< frames of the stream (before dropping)
  std::int64_t frames_processed = 0;      ///< frames SLAM got
  std::int64_t frames_lost = 0;           ///< frames SLAM reported as lost
  double wall_s = kNaN;                   ///< wall time of the whole sample
  /// The budget gate's keep fraction the sample ran at (1 / keep_every; NaN: fixed-rate dropping).
  double keep_fraction = kNaN;
  /// The sample's run cut into short windows (empty when windows were not measured).
  std::vector<WindowRecord> windows;
  /// MS parameters of the stream SLAM got: statistics of the divergence between consecutive kept
  /// frames, per divergence measure (e.g. "intensity_kl", "depth_kl").
  std::map<std::string, SeriesStats> divergence;
};

/// The objectives a DSE minimises.
enum class Objective { kAte, kTime, kMemory, kEnergy };
/// Parses "ate,time,memory,energy" (any non-empty subset, no repeats); throws DseError.
[[nodiscard]] std::vector<Objective> parse_objectives(std::string_view list);
[[nodiscard]] std::string objective_name(Objective objective);  ///< "ate", "time", ...
/// The record's value of the objective: ate_m, time_per_frame_ms, memory_mb, energy_j_per_frame.
[[nodiscard]] double objective_value(const SampleRecord& record, Objective objective);
/// Objective vectors of the successful records with finite values, and their indices in `records`.
struct ObjectiveTable {
  std::vector<std::vector<double>> points;
  std::vector<std::size_t> record_index;
};
[[nodiscard]] ObjectiveTable objective_table(std::span<const SampleRecord> records,
                                             std::span<const Objective> objectives);
/// Indices (into `records`) of the non-dominated successful records, ordered by ATE.
[[nodiscard]] std::vector<std::size_t> pareto_front(std::span<const SampleRecord> records,
                                                    std::span<const Objective> objectives);

enum class SamplerKind {
  kRandom,  ///< uniform over the space (the paper's DSE)
  kRefine,  ///< random start, then local perturbations of members of the current front
};
[[nodiscard]] SamplerKind parse_sampler(std::string_view name);  ///< "random" | "refine"
[[nodiscard]] std::string sampler_name(SamplerKind kind);

struct SamplerOptions {
  SamplerKind kind = SamplerKind::kRandom;
  std::uint64_t seed = 1;
  /// refine: fraction of the budget sampled uniformly before refinement starts (at least one
  /// sample beyond the defaults).
  double initial_fraction = 0.3;
  /// refine: standard deviation of a perturbation, as a fraction of the parameter's range (in
  /// log space for log-scale parameters).
  double step = 0.15;
  std::vector<Objective> objectives{Objective::kAte, Objective::kTime};  ///< refine: front by these
  /// Throws DseError if a value is out of its domain (fractions in (0, 1], step > 0).
  void validate() const;
};

/// Proposes samples. Stateless between calls apart from what `done` carries, so that a resumed
/// or sharded run proposes the same points for the same (seed, id, done).
class Sampler {
 public:
  Sampler(const ParamSpace& space, SamplerOptions options);
  /// The point for global sample id `id` out of a budget of `budget`. Ids below
  /// space.keep_every.size() are the defaults; the random sampler depends only on (seed, id); the
  /// refine sampler also on `done` (the finished records of this run).
  [[nodiscard]] SamplePoint propose(std::int64_t id, std::int64_t budget,
                                    std::span<const SampleRecord> done) const;

 private:
  SamplePoint random_point(std::int64_t id) const;
  SamplePoint refine_point(std::int64_t id, std::span<const SampleRecord> done) const;
  ParamSpace space_;
  SamplerOptions options_;
  slam::ParamSet base_;  ///< defaults overridden by fixed
};

/// A shard of the id space: this process runs ids with id % count == index.
struct Shard {
  int index = 0;
  int count = 1;
  /// Parses "i/n" with 0 <= i < n; throws DseError.
  [[nodiscard]] static Shard parse(std::string_view text);
  [[nodiscard]] bool owns(std::int64_t id) const { return id % count == index; }
};

// ---- Results file (CSV, one row per finished sample, append-only) ----

/// The column names of a results file for this pipeline and these divergence measures.
/// Fixed columns, then "param.<name>" per described parameter, then
/// "ms.<measure>.<stat>" for stat in max, mean, variance, p50, p95, p99, then "keep_fraction" and
/// "windows:<stride>+<stride>:<stat>|<stat>|..." (window_strides(), the
/// window_statistic_candidates() names). The windows field holds the windows separated by ';',
/// each "t_begin frames_in kept lost rpe_m rpe_deg" followed by the value of every stride x
/// measure (in header order) x statistic (in the column's order), "nan" for NaN.
[[nodiscard]] std::vector<std::string> results_header(
    const std::vector<slam::ParamDescription>& descriptions,
    const std::vector<std::string>& measures);
[[nodiscard]] std::string format_results_row(const SampleRecord& record,
                                             const std::vector<std::string>& header);
/// Parses one row written by format_results_row with the same header (DseError on a bad row).
[[nodiscard]] SampleRecord parse_results_row(const std::string& line,
                                             const std::vector<std::string>& header,
                                             const std::vector<slam::ParamDescription>& descriptions);

/// A results file being appended to. Opening an existing file checks that its header is the
/// expected one (DseError otherwise: a different space or pipeline), reads its rows (the resume
/// state), and cuts off an incomplete last line left by an interrupted run.
class ResultsFile {
 public:
  ResultsFile(std::filesystem::path path, const std::vector<slam::ParamDescription>& descriptions,
              const std::vector<std::string>& measures);
  [[nodiscard]] const std::vector<SampleRecord>& records() const { return records_; }
  [[nodiscard]] bool has(std::int64_t id) const;
  /// Appends one row and flushes it to the file before returning. Throws DseError on I/O failure.
  void append(const SampleRecord& record);
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::vector<slam::ParamDescription> descriptions_;
  std::vector<std::string> header_;
  std::vector<SampleRecord> records_;
};

/// Reads a complete results file (DseError naming file:line for a malformed row). The divergence
/// measures are taken from the header.
[[nodiscard]] std::vector<SampleRecord> read_results(
    const std::filesystem::path& path, const std::vector<slam::ParamDescription>& descriptions);

/// Merges shard results files into `out`: the headers must be identical; rows are kept once per
/// id (a duplicated id with different content is an error) and written sorted by id. Returns the
/// number of rows written.
std::size_t merge_results(const std::vector<std::filesystem::path>& inputs,
                          const std::filesystem::path& out);

}  // namespace slamadapt::profiles
