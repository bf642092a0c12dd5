// Profile files: the Pareto front of one SLAM pipeline as YAML (docs/profile-format.md).
//
//   format: slamadapt-profiles/1
//   pipeline: kinfu                       # slam::Pipeline::name() it is for
//   provenance: {dataset: ..., method: ..., date: ..., command: ...}
//   divergence: {intensity: intensity_kl, depth: depth_kl,    # optional: how the bounds were
//                stride: kept, statistic: window_quantile,    #   measured (what the switcher must
//                window_frames: 5, quantile: 0.75,            #   compare them with)
//                bound: {window_s: 1.0, quantile: 0.9}}
//   run: {gate: "budget:photometric", switch_cost: energy,    # optional: how a run uses these
//         down_margin: 0.8, down_dwell_s: 1.0}                #   profiles (its defaults)
//   objectives: [ate_m, time_per_frame_ms]                    # minimised metrics of the front
//   profiles:
//     - name: fast
//       params: {icp_iterations: 4, voxel_size_m: 0.02}
//       keep_fraction: 0.5                # optional: the gate's budget it was measured at
//       ms_bound: {intensity: 0.4, depth: 0.3}
//       metrics: {ate_m: 0.05, time_per_frame_ms: 12.0, memory_mb: 300, energy_j_per_frame: 0.1}
//
// Loading validates everything and reports every problem at once, each with file, line, column and
// key; a file with any error yields no ProfileFile at all (never half-loaded). Warnings (a dominated
// profile, an unknown metric) leave the file usable. The parser never throws on bad text and never
// crashes on garbage (fuzzed: tests/fuzz/profile_file_fuzz.cpp).
#pragma once

#include <map>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::profiles {

inline constexpr std::string_view kProfileFormat = "slamadapt-profiles/1";

/// The most profiles a file (and a Runtime) takes. A Pareto front is tens of points, so a longer
/// list is a mistake (a DSE results table, not its front); set-up grows with the count (YAML
/// parsing, validation, the n x n switch-cost matrix and the pairwise front check: 1,024 full kinfu
/// profiles, 0.9 MB, add about 1 s; docs/BENCHMARKS.md). Beyond it, loading fails with an error
/// naming the count before any profile is parsed.
inline constexpr std::size_t kMaxProfiles = 1024;
/// The largest profile file load_profile_file reads (bytes): a bigger file is refused at once,
/// before the YAML parser spends seconds on it (yaml-cpp reads about 1 MB/s here). 1,024 profiles
/// with every kinfu parameter take 0.9 MB.
inline constexpr std::size_t kMaxProfileFileBytes = 2 * 1024 * 1024;

using MsBound = policies::MsBound;        ///< `ms_bound:`, in the units of the file's measure
using Metrics = policies::ProfileMetrics;  ///< `metrics:` (ate_m and time_per_frame_ms required)

/// The one profile type, from file to switcher: name (unique in its file, non-empty), MS bound and
/// metrics (the part the switcher sees, policies::ProfilePoint), plus the pipeline parameters
/// (missing names: the pipeline's default).
struct Profile : policies::ProfilePoint {
  slam::ParamSet params;
  /// The budget gate's keep fraction the profile was measured with (`keep_fraction:`, in (0, 1]);
  /// with the budget gate, the runtime holds it while the profile is active. Unset: the run's.
  std::optional<double> keep_fraction;
  bool operator==(const Profile&) const = default;
};

struct Provenance {
  std::string dataset;  ///< what the front was measured on
  std::string method;   ///< how (e.g. "dse random 200 samples x 4 drop rates")
  std::string date;     ///< when (ISO 8601 recommended)
  std::string command;  ///< the command that made it
  /// Where the energy metrics come from: "rapl" (Linux powercap energy counters, measured),
  /// "modelled" (CPU time x a power figure), or "" (not said; optional key).
  std::string energy_source;
  bool operator==(const Provenance&) const = default;
};

/// How the MS bounds were measured (optional section; empty strings / unset when absent). Two kinds:
///   - window bounds (statistic "raw" or "window_quantile", the runtime's): the bound is in the
///     switcher's own statistic (policies/divergence_statistic.hpp) of `intensity` / `depth` at
///     `stride`, so a run must use the same measure, stride and statistic (check_run_divergence);
///   - whole-stream bounds (statistic "max", "mean" or "pNN", files before window bounds): a
///     statistic of a whole stream's divergences, with no stride or window recorded; loaded as
///     before, compared only by measure.
struct DivergenceInfo {
  std::string intensity;  ///< intensity measure name, e.g. "intensity_kl"
  std::string depth;      ///< depth measure name, e.g. "depth_kl"
  /// "raw" | "window_quantile" (window bounds), or "max" | "mean" | "pNN" (whole-stream bounds).
  std::string statistic;
  std::string stride;     ///< "kept" | "consecutive" (window bounds; required with them)
  std::optional<int> window_frames;  ///< window_quantile: W, 1..64 (required with it)
  std::optional<double> quantile;    ///< window_quantile: q in (0, 1] (required with it)
  /// `bound:` how the DSE made a bound from short windows of the stream: their length (s, > 0)
  /// and the quantile (in (0, 1]) taken over the windows where the profile tracked.
  std::optional<double> bound_window_s;
  std::optional<double> bound_quantile;
  bool operator==(const DivergenceInfo&) const = default;
  [[nodiscard]] bool empty() const { return *this == DivergenceInfo{}; }
  /// True for window bounds (statistic "raw" or "window_quantile").
  [[nodiscard]] bool window_bounds() const;
  /// The run-time statistic of window bounds (nullopt for whole-stream bounds or none).
  [[nodiscard]] std::optional<policies::StatisticSpec> statistic_spec() const;
  /// The divergence section for window bounds in `spec` at `stride`.
  [[nodiscard]] static DivergenceInfo for_window_bounds(std::string intensity, std::string depth,
                                                        policies::DivergenceStride stride,
                                                        const policies::StatisticSpec& spec);
  /// "intensity_kl/depth_kl, stride kept, statistic q0.75w5" (for messages).
  [[nodiscard]] std::string describe() const;
};

/// What a run compares with the bounds: its intensity and depth measure names, stride and
/// statistic (slamadapt::runtime fills it from RuntimeOptions).
struct RunDivergence {
  std::string intensity;
  std::string depth;
  policies::DivergenceStride stride = policies::DivergenceStride::kKept;
  policies::StatisticSpec statistic;
  [[nodiscard]] std::string describe() const;
};

/// "" when a run measuring `run` may use bounds measured as `file` says, else one line naming
/// both (what differs: measure, stride or statistic). A file without a divergence section is
/// accepted (nothing to compare); whole-stream bounds are compared by measure only (their statistic
/// is not a run-time one). `file_name` starts the message.
[[nodiscard]] std::string divergence_mismatch(const DivergenceInfo& file, const RunDivergence& run,
                                              const std::string& file_name);

/// How a run should use the file's profiles (optional `run:` section): the gate they were measured
/// with and the switch settings chosen for their bounds. A run that holds the file takes each one it
/// was not told otherwise (`slamadapt run --gate / --switch-cost / --down-margin / --down-dwell`).
/// Empty / unset when absent.
struct RunSettings {
  std::string gate;                    ///< a gate spec (`--gate`), e.g. "budget:photometric"
  std::string switch_cost;             ///< "time" | "energy" (`--switch-cost`)
  std::optional<double> down_margin;   ///< policies::SwitcherOptions::down_margin, in (0, 1]
  std::optional<double> down_dwell_s;  ///< policies::SwitcherOptions::down_dwell_s, >= 0
  bool operator==(const RunSettings&) const = default;
  [[nodiscard]] bool empty() const { return *this == RunSettings{}; }
};

/// The camera a file's profiles were measured with (optional `camera:` section; width 0 when
/// absent): image size in pixels and pinhole intrinsics in pixels at that size.
struct CameraInfo {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  bool operator==(const CameraInfo&) const = default;
  [[nodiscard]] bool empty() const { return width == 0; }
  /// "640x480 fx 517.3 fy 516.5 cx 318.6 cy 255.3".
  [[nodiscard]] std::string describe() const;
};

/// One component of a recording's difficulty: the divergence between each frame and the one
/// before it, in the measure's units (nearest statistics of profiles::summarize).
struct DifficultyRange {
  double p50 = 0.0, p95 = 0.0, max = 0.0;  ///< finite, 0 <= p50 <= p95 <= max
  bool operator==(const DifficultyRange&) const = default;
};

/// The difficulty of the recording a file's profiles were validated on (optional `difficulty:`
/// section; frames 0 when absent): Table I's consecutive-frame row (skip 1) in the file's
/// divergence measures (divergence.intensity, depth_kl). A run warns when the stream leaves it
/// (policies::DifficultyWatch).
struct DifficultyInfo {
  std::int64_t frames = 0;  ///< frame pairs summarised (> 0 when present)
  DifficultyRange intensity, depth;
  bool operator==(const DifficultyInfo&) const = default;
  [[nodiscard]] bool empty() const { return frames == 0; }
};

/// How far a source's camera may be from a file's for its profiles to apply: focal lengths within
/// this fraction, principal point within this fraction of the image size (2 %).
inline constexpr double kCameraTolerance = 0.02;

/// "" when a source with this image size and these intrinsics is the file's camera (within
/// kCameraTolerance; size exact), else one line naming the file and both cameras. A file without
/// a camera section gets "FILE: does not say which camera its profiles were measured with".
[[nodiscard]] std::string camera_mismatch(const CameraInfo& file, const CameraInfo& source,
                                          const std::string& file_name);

struct ProfileFile {
  std::string pipeline;
  Provenance provenance;
  CameraInfo camera;
  DifficultyInfo difficulty;
  DivergenceInfo divergence;
  RunSettings run;
  std::vector<std::string> objectives;  ///< metric names; the front is minimal in these
  std::vector<Profile> profiles;        ///< at least one
  bool operator==(const ProfileFile&) const = default;
};

struct Diagnostic {
  enum class Severity { kError, kWarning };
  Severity severity = Severity::kError;
  std::string file;  ///< as given to the parser
  int line = 0;      ///< 1-based; 0 when not known
  int column = 0;    ///< 1-based; 0 when not known
  std::string key;   ///< path of the offending key, e.g. "profiles[2].params.icp_iterations"
  std::string message;
  /// "file:line:column: error: key: message" (the compiler style editors understand).
  [[nodiscard]] std::string to_string() const;
};

struct LoadResult {
  std::optional<ProfileFile> file;       ///< set only when there is no error
  std::vector<Diagnostic> diagnostics;   ///< errors and warnings, in file order
  [[nodiscard]] bool ok() const { return file.has_value(); }
  [[nodiscard]] std::size_t error_count() const;
  [[nodiscard]] std::size_t warning_count() const;
  /// All diagnostics, one per line.
  [[nodiscard]] std::string report() const;
};

/// What the file is validated against (slam::Pipeline::name() and describe_params()).
struct PipelineInfo {
  std::string name;
  std::vector<slam::ParamDescription> params;
};

/// Parses and validates YAML text. `file_name` is used in diagnostics only. Without `pipeline`,
/// parameter names are not checked and each value's type is taken from the YAML scalar (true/false
/// -> bool, an integer literal -> int, another number -> real, anything else -> string). With it, the
/// file's pipeline must match and every parameter must exist and fit its type, range and choices.
/// Never throws (except std::bad_alloc).
[[nodiscard]] LoadResult parse_profile_text(std::string_view text, const std::string& file_name,
                                            const PipelineInfo* pipeline = nullptr);

/// Reads and parses a file; an unreadable file is one error diagnostic.
[[nodiscard]] LoadResult load_profile_file(const std::string& path,
                                           const PipelineInfo* pipeline = nullptr);

/// Thrown by load_profile_file_or_throw; what() holds the full report.
class ProfileFileError : public std::runtime_error {
 public:
  ProfileFileError(const std::string& what, std::vector<Diagnostic> diagnostics)
      : std::runtime_error(what), diagnostics_(std::move(diagnostics)) {}
  [[nodiscard]] const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

/// load_profile_file, throwing ProfileFileError when there is any error. Warnings are returned in
/// `warnings` when given.
[[nodiscard]] ProfileFile load_profile_file_or_throw(const std::string& path,
                                                     const PipelineInfo* pipeline = nullptr,
                                                     std::vector<Diagnostic>* warnings = nullptr);

/// YAML text of `file` (format line first; reals written so that they read back bit-exactly and as
/// reals; strings quoted). parse_profile_text(write_profile_text(f)) reproduces f.
[[nodiscard]] std::string write_profile_text(const ProfileFile& file);

/// Writes write_profile_text(file) to `path`. Throws std::runtime_error on I/O failure.
void write_profile_file(const std::string& path, const ProfileFile& file);

/// Cost of switching the pipeline from parameter set `from` to `to`: the most expensive
/// ParamDescription::apply among the parameters whose value differs (a name missing from one set is
/// compared with its default). Unknown names count as kReinit.
[[nodiscard]] slam::ApplyMode switch_cost(const slam::ParamSet& from, const slam::ParamSet& to,
                                          const std::vector<slam::ParamDescription>& params);

}  // namespace slamadapt::profiles
