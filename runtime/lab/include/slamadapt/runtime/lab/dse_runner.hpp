// Executing a design space exploration: run the SLAM pipeline on a stream at a frame-drop rate,
// measure the objectives and the stream's MS parameters, over many samples, in parallel worker
// processes (one sample each at a time), appending every finished sample to the results file.
// Sampling, front and file formats are in slamadapt/profiles/dse.hpp; this part needs frames and
// SLAM. One sample (run_sample): SLAM gets frames 0, k, 2k, ... (or those a budget gate keeps at
// 1/k); recorded are the MS parameters (statistics of consecutive-frame divergence of that
// stream), per window its RPE and the run-time statistic's largest value (bounds from windows),
// ATE (m), time per frame (ms, CPU or wall), peak memory (MiB; NaN when not measurable) and energy
// per input frame (J; RAPL when readable, else CPU time x cpu_power_w). A sample fails (recorded
// with the reason, never dropped) when the pipeline throws, the worker dies or times out, fewer
// than 3 poses have ground truth, or tracking is lost on more than max_lost_fraction of its frames.
// Each figure's definition: docs/dse.md, "What one sample measures" and "Bounds from windows".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/dse_front.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

/// The frames of a source held in memory (read once per process; samples run on it many times).
struct LoadedStream {
  std::string uri;
  SourceInfo info;
  std::vector<Frame> frames;
  std::int64_t skipped = 0;  ///< frames the source skipped as bad
};

/// Opens `uri` and reads up to `max_frames` frames (all when unset), without colour. Throws
/// SourceError (bad string, unreadable dataset) or std::runtime_error (source failed, fewer than
/// 2 frames).
[[nodiscard]] LoadedStream load_stream(const std::string& uri,
                                       std::optional<std::int64_t> max_frames = std::nullopt);

struct SampleRunOptions {
  std::string pipeline = "kinfu";  ///< slam::make_pipeline name
  /// Energy model: joules per CPU-second (watts of one busy core). 2.0 W is the order of one
  /// big core of an embedded ARM SoC (the paper's ODROID-XU3 class); set it for your board.
  double cpu_power_w = 2.0;
  enum class Clock { kCpu, kWall };
  /// The clock of time_per_frame_ms (the `time` objective): process CPU time (all threads) or wall.
  Clock time_clock = Clock::kCpu;
  /// A sample whose tracking is lost on more than this fraction of frames fails. In [0, 1].
  double max_lost_fraction = 0.5;
  /// The divergence measures recorded as MS parameters: all of them by default.
  DivergenceOptions divergence = all_divergence_measures();
  /// Empty: fixed-rate dropping. A budget gate spec (check_budget_gate_spec, e.g.
  /// "budget:photometric"): the runtime's gate at keep fraction 1/keep_every picks the frames (an
  /// offline Runtime: switching off, one profile, a full battery, backlog terms at 0).
  std::string gate;
  /// Window length for window bounds, seconds of stream time (> 0). Default 1 s: several windows
  /// per sample even on a 240-frame stream, short enough that one exposure step or fast swing is
  /// one window's event (docs/dse.md, "Bounds from windows").
  double window_s = 1.0;

  [[nodiscard]] static DivergenceOptions all_divergence_measures();
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Names of the measures recorded (to_string of each, in Measure order): results-file columns.
[[nodiscard]] std::vector<std::string> dse_measure_names(const DivergenceOptions& options);

/// Runs one sample in this process (what it records: the top of this file). Never throws for a
/// SLAM failure: the record says it failed and why.
[[nodiscard]] profiles::SampleRecord run_sample(const LoadedStream& stream,
                                                const profiles::SamplePoint& point,
                                                const SampleRunOptions& options);

struct DseOptions {
  std::int64_t budget = 0;        ///< total samples over all shards, > 0
  int workers = 1;                ///< parallel samples (worker processes), >= 1
  profiles::Shard shard;          ///< the ids this run owns
  profiles::SamplerOptions sampler;
  SampleRunOptions run;
  std::optional<std::int64_t> max_frames;  ///< frames of the source used (all when unset)
  /// Kill a sample's worker after this many seconds and record it as failed (0 = no limit).
  double sample_timeout_s = 0.0;
  /// argv that starts a worker process (`slamadapt dse-worker ...` minus the stream arguments,
  /// which run_dse appends). Empty: run every sample in this process, one at a time (workers must
  /// then be 1; used by tests and by --workers 1 --in-process).
  std::vector<std::string> worker_command;
  bool progress = true;           ///< a progress bar with ETA on stderr
  /// Wall seconds after which no new sample is started (0: none); the samples running finish, the
  /// rest are left for a resumed run (DseSummary::left).
  double time_budget_s = 0.0;
  /// Throws profiles::DseError naming the option.
  void validate() const;
};

struct DseSummary {
  std::int64_t owned = 0;     ///< ids of this shard below the budget
  std::int64_t resumed = 0;   ///< already in the results file (not run again)
  std::int64_t ran = 0;       ///< run now
  std::int64_t failed = 0;    ///< of those, failed
  std::int64_t left = 0;      ///< not started: the time budget ran out (a resumed run takes them)
  double wall_s = 0.0;
};

/// Runs every id this shard owns that `results` does not hold yet, appending each as it finishes.
/// `stream` is used for in-process runs (worker_command empty) and may be null otherwise.
DseSummary run_dse(const profiles::ParamSpace& space, const std::string& source_uri,
                   const DseOptions& options, profiles::ResultsFile& results,
                   const LoadedStream* stream);

/// The worker side of run_dse: loads the stream, then for each results row read from stdin (a
/// sample to run) writes the finished record's row to the original stdout and flushes. Everything
/// else the process prints goes to stderr. Returns the process exit code.
int run_dse_worker(const std::string& source_uri, std::optional<std::int64_t> max_frames,
                   const SampleRunOptions& options);

// ---- Plots (PNG, OpenCV) and analysis text ----

/// Figure 6: ATE against time per frame, every successful sample grey, the front (by `objectives`)
/// red and joined, the default configuration (id 0) marked blue.
void plot_ate_vs_time(const std::vector<profiles::SampleRecord>& records,
                      const std::vector<profiles::Objective>& objectives, const std::string& path,
                      const std::string& title);
/// Figure 3: ATE against the `statistic` of each divergence measure for the default configuration
/// at each drop rate (one panel per measure; points labelled with keep_every; samples that failed
/// by losing track are drawn hollow; the Spearman figure in each heading is over all points).
void plot_ate_vs_divergence(const std::vector<profiles::SampleRecord>& records,
                            const std::vector<std::string>& measures, const std::string& statistic,
                            const std::string& path, const std::string& title);

/// Markdown: per measure and statistic the Spearman correlation with ATE (over the default
/// configuration's drop-rate sweep, and over all successful samples), the front, and the
/// figure-6 check (fastest front member with ATE no worse than the default, and the most accurate
/// one at no more time).
[[nodiscard]] std::string dse_report(const std::vector<profiles::SampleRecord>& records,
                                     const std::vector<profiles::Objective>& objectives,
                                     const std::vector<std::string>& measures);

/// Markdown: "Bounds from windows" — the windows measured and tracked, and per measure and
/// statistic (profiles::window_rank_correlations) the Spearman correlation with the windows' RPE
/// (translation, rotation) and with "not tracked", best first by translation.
[[nodiscard]] std::string dse_window_report(const std::vector<profiles::SampleRecord>& records,
                                            const std::vector<std::string>& measures,
                                            const profiles::WindowTarget& target, double window_s);

}  // namespace slamadapt::runtime
