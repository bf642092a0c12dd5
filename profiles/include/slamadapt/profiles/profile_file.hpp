// Profile files: the Pareto front of one SLAM pipeline as YAML (docs/profile-format.md).
//
//   format: slamadapt-profiles/1
//   pipeline: kinfu                       # slam::Pipeline::name() it is for
//   provenance: {dataset: ..., method: ..., date: ..., command: ...}
//   divergence: {intensity: kl, depth: kl, statistic: max}   # optional: how the bounds were measured
//   objectives: [ate_m, time_per_frame_ms]                    # minimised metrics of the front
//   profiles:
//     - name: fast
//       params: {icp_iterations: 4, voxel_size_m: 0.02}
//       ms_bound: {intensity: 0.4, depth: 0.3}
//       metrics: {ate_m: 0.05, time_per_frame_ms: 12.0, memory_mb: 300, energy_j_per_frame: 0.1}
//
// Loading validates everything and reports every problem at once, each with file, line, column and
// key; a file with any error yields no ProfileFile at all (never half-loaded). Warnings (a dominated
// profile, an unknown metric) leave the file usable. The parser never throws on bad text and never
// crashes on garbage (fuzzed: tests/fuzz/profile_file_fuzz.cpp).
#pragma once

#include <map>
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

/// How the MS bounds were measured (optional section; empty strings when absent).
struct DivergenceInfo {
  std::string intensity;  ///< intensity measure name, e.g. "kl"
  std::string depth;      ///< depth measure name
  std::string statistic;  ///< "max", "mean" or "pNN" (quantile, e.g. "p95")
  bool operator==(const DivergenceInfo&) const = default;
};

struct ProfileFile {
  std::string pipeline;
  Provenance provenance;
  DivergenceInfo divergence;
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
