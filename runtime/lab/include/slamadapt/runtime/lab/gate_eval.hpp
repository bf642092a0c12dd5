// Judging the frame gate: does it lose less accuracy than keeping 1 frame in K (the throttle)?
// (`slamadapt gate-eval`, docs issue 13.)
//
// Which frames a throttle keeps matters as much as how many: on TUM fr1_rpy, keep 1 in 3 started
// at frame 0, 1 or 2 gave ATE 0.170, 0.121 and 0.086 m. So one throttle run proves nothing, and a
// gate is compared with the throttle at *every* phase and at nearby budgets of its own. For each
// stream (the whole source, and with `segments` = N > 1 also each of N equal consecutive index
// ranges as a stream of its own) and each keep fraction F, run_gate_eval runs:
//
//   every     every frame (once per stream; the accuracy ceiling)
//   throttle  K = round(1/F), frames P, P + K, P + 2K, ... of the stream, for every P in [0, K)
//   gate      each gate spec at the budget F, and at F * factor for each nearby factor (clamped
//             to 1), so that a gate's result is seen as a curve, not a lucky point
//
// Every row is one real offline run of the Runtime: block_when_full (nothing dropped for lack of
// room), a fixed full battery, switching off, one profile (the pipeline's defaults with `params`
// over them). Its ATE is TUM's evaluate_ate (slam::compute_ate: association, rigid alignment, RMSE)
// of the poses of the processed frames against their ground truth, the rule of `slamadapt run`
// (failed frames have no pose; lost frames keep the last good one and count).
//
// Gates are named by the specs of `slamadapt run --gate` (core/gate_spec.hpp); only budget specs
// are compared, since only they are given a keep fraction: "budget:M1[+M2...]" is GateMode::kBudget
// with RuntimeOptions::budget_measures {M1, M2, ...}, e.g. "budget:photometric", or
// "budget:intensity_kl" (the paper's KL measure held at the same frame count as the throttle).
//
// Outputs (GateEvalPaths): results.csv (one row per run), table.md (per stream and keep
// fraction: every-frame ATE; throttle median, min and max over the phases with their kept counts;
// each gate's ATE at the budget with its kept count and its ratio to the throttle median, the ATE
// range at the nearby budgets, and the verdict "≤ throttle median?"), plot.png (ATE against the
// kept fraction).
#pragma once

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/source.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::runtime {

/// Checks that `spec` is a gate spec (apply_gate_spec) with a keep budget (GateMode::kBudget).
/// Throws std::invalid_argument naming the spec and what was expected.
void check_budget_gate_spec(std::string_view spec);

/// What one run measured (one row of results.csv).
struct GateEvalRow {
  int segment = 0;         ///< 0: the whole stream; 1..N: segment i of N
  std::int64_t begin = 0;  ///< first frame index of the stream run (source index)
  std::int64_t end = -1;   ///< one past its last frame index; -1: to the source's end (unknown)
  /// "every", "throttle", or the gate spec's text ("budget:photometric").
  std::string policy;
  /// The target keep fraction F of the comparison this row belongs to (1 for "every").
  double keep_fraction = 1.0;
  int keep_every = 0;          ///< throttle: K = round(1/F); 0 otherwise
  int phase = 0;               ///< throttle: P in [0, K); 0 otherwise
  double budget_factor = 1.0;  ///< gate: the budget is F * factor (1 = at the budget); 1 otherwise
  /// gate: the keep fraction the gate was given, min(1, F * factor); NaN otherwise.
  double budget_keep_fraction = std::numeric_limits<double>::quiet_NaN();

  std::uint64_t frames_in = 0;  ///< frames pushed into the runtime
  std::uint64_t kept = 0;       ///< kept by the gate
  std::uint64_t processed = 0;  ///< reached the pipeline
  std::uint64_t lost = 0;       ///< processed frames the pipeline reported lost
  /// ATE RMSE after alignment, metres; NaN when it could not be computed (`ate_note` says why).
  double ate_rmse_m = std::numeric_limits<double>::quiet_NaN();
  std::size_t ate_pairs = 0;  ///< poses associated with ground truth
  std::string ate_note;       ///< empty when the ATE is there
  double slam_s = 0.0;        ///< total time in Pipeline::process, seconds
  double wall_s = 0.0;        ///< the run, from opening the source to the runtime's stop, seconds

  [[nodiscard]] bool is_every() const { return policy == "every"; }
  [[nodiscard]] bool is_throttle() const { return policy == "throttle"; }
  [[nodiscard]] bool is_gate() const { return !is_every() && !is_throttle(); }
  /// kept / frames_in (NaN when no frame came in).
  [[nodiscard]] double kept_fraction() const;
};

/// "every", "throttle K=3 P=1", "budget:photometric F=1/2", "budget:photometric F=1/2x0.85", with
/// "segment 2/4 " before it for segment rows (`segments` = N).
[[nodiscard]] std::string describe(const GateEvalRow& row, int segments = 1);

/// "1/3" when 1/f is an integer (to 1e-9), else the shortest of %.4g ("0.425").
[[nodiscard]] std::string format_keep_fraction(double f);

/// Metres for tables and progress lines: 4 decimals, more below 1 cm so that 3 significant digits
/// show ("0.0421", "0.000871"); "–" when not finite.
[[nodiscard]] std::string format_ate_m(double ate_m);

/// Called after each run: its 1-based number, the number of runs, and its row.
using GateEvalProgress = std::function<void(std::size_t run, std::size_t runs, const GateEvalRow&)>;

/// The runtime options gate-eval starts from: RuntimeOptions{} with the backlog terms of the gate
/// and of the keep budget at 0. Offline playback (block_when_full) runs the gate ahead of SLAM, so
/// the SLAM queue is full most of the time; with the product's live defaults that backlog would
/// halve every budget, and the gate would be judged at a budget it was never given. The SLAM
/// watchdog is 600 s instead of 5 s (kGateEvalWatchdogS): an offline study judges accuracy, and on a
/// loaded machine a frame can take longer than 5 s of wall time (seen: every-frame and throttle runs
/// stopped as "stalled" under load 15 on 2 cores); a real hang still ends the run.
inline constexpr double kGateEvalWatchdogS = 600.0;
[[nodiscard]] RuntimeOptions gate_eval_runtime_options();

struct GateEvalOptions {
  /// The frame source (open_source string), e.g. "tum:/data/fr1_rpy". Required.
  std::string source;
  /// Keep fractions F to compare at, each in (0, 1]; at least one.
  std::vector<double> keep_fractions{1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 8};
  /// Nearby budgets of each gate: F * factor, each factor finite and > 0 (1 is the budget itself
  /// and is refused as a repeat); may be empty.
  std::vector<double> nearby_factors{0.85, 1.15};
  /// Budget gate specs (check_budget_gate_spec); may be empty (every frame and throttle only).
  std::vector<std::string> gates{"budget:align@path", "budget:photometric", "budget:intensity_kl"};
  /// 1: the whole stream. N > 1: also each of N equal consecutive index ranges as a stream with
  /// its own every-frame and throttle rows (needs a source that knows its length, and >= 3 frames
  /// per segment).
  int segments = 1;
  /// Use only the first N frames of the source (> 0; all when unset).
  std::optional<std::int64_t> max_frames;
  /// slam::make_pipeline name, and parameters applied over its defaults (validated against it).
  std::string pipeline = std::string(slam::kDefaultPipeline);
  slam::ParamSet params;
  /// What every run starts from. run_gate_eval sets per run: block_when_full = true, switching =
  /// false, gate.mode, gate.keep_every, gate.keep_phase, gate.budget.keep_fraction,
  /// budget_measures; the rest is used as given.
  RuntimeOptions runtime = gate_eval_runtime_options();
  /// Called after each run (may be empty). Runs happen one at a time on the calling thread.
  GateEvalProgress progress;

  /// Throws std::invalid_argument naming every broken field (one line each).
  void validate() const;
};

/// Runs every comparison (see the top of this file), one run at a time, in the order: for each
/// stream (whole, then segments 1..N), every frame, then for each F the throttle phases and each
/// gate at F and at its nearby budgets. Throws std::invalid_argument (options), SourceError (the
/// source cannot be opened), slam::ParamError (bad parameters) or std::runtime_error (the source
/// failed during a run). A run whose SLAM faulted stays a row, with NaN ATE and the reason.
[[nodiscard]] std::vector<GateEvalRow> run_gate_eval(const GateEvalOptions& options);

/// The frames of `inner` whose index is in [begin, end) (end < 0: to the end): the frames before
/// `begin` are pulled and dropped, the stream ends at `end`. Nothing is renumbered: frames keep
/// the source's index and timestamps. The index is Frame::index, or the frame's position among the
/// frames `inner` delivered when the source gives -1. SourceInfo::frame_count is the range's length
/// when known. Throws std::invalid_argument unless 0 <= begin and (end < 0 or begin < end).
[[nodiscard]] std::unique_ptr<FrameSource> make_index_range_source(
    std::unique_ptr<FrameSource> inner, std::int64_t begin, std::int64_t end);

// ---- Summary: what table.md and plot.png show ----

/// One gate in one comparison.
struct GateEvalGateResult {
  std::string gate;                                         ///< the spec
  double ate_m = std::numeric_limits<double>::quiet_NaN();  ///< at the budget F
  std::uint64_t kept = 0;                                   ///< at the budget F
  /// ate_m / the throttle median (NaN when either is missing).
  double ratio_to_throttle_median = std::numeric_limits<double>::quiet_NaN();
  /// Smallest and largest finite ATE at the nearby budgets (NaN when there is none).
  double nearby_min_m = std::numeric_limits<double>::quiet_NaN();
  double nearby_max_m = std::numeric_limits<double>::quiet_NaN();
  std::size_t nearby_runs = 0;     ///< nearby-budget rows
  std::size_t nearby_missing = 0;  ///< of those, without an ATE
  /// ate_m <= the throttle median; false when either is missing (then `verdict` says "n/a").
  bool at_or_below_throttle_median = false;
  std::string verdict;  ///< "yes", "no" or "n/a"
};

/// One stream and keep fraction: the every-frame run, the throttle phases, the gates.
struct GateEvalComparison {
  int segment = 0;
  std::int64_t begin = 0;
  std::int64_t end = -1;
  std::uint64_t frames_in = 0;  ///< of the every-frame run
  double keep_fraction = 1.0;   ///< F
  int keep_every = 0;           ///< K of its throttle rows (0 when there are none)
  double every_ate_m = std::numeric_limits<double>::quiet_NaN();
  /// Over the phases with an ATE (NaN when none has one; median of an even count: the mean of the
  /// two middle values).
  double throttle_median_m = std::numeric_limits<double>::quiet_NaN();
  double throttle_min_m = std::numeric_limits<double>::quiet_NaN();
  double throttle_max_m = std::numeric_limits<double>::quiet_NaN();
  std::size_t throttle_phases = 0;   ///< rows
  std::size_t throttle_missing = 0;  ///< of those, without an ATE
  std::uint64_t throttle_kept_min = 0;
  std::uint64_t throttle_kept_max = 0;
  std::vector<GateEvalGateResult> gates;  ///< in the order of the rows
};

/// Groups `rows` (as run_gate_eval returns them) by stream and keep fraction, in row order.
[[nodiscard]] std::vector<GateEvalComparison> summarise_gate_eval(
    const std::vector<GateEvalRow>& rows);

// ---- Writers. Each checks its stream: a failed write throws std::runtime_error naming the file.

/// Column names of results.csv, in order.
inline constexpr const char* kGateEvalCsvHeader =
    "segment,begin,end,policy,keep_fraction,keep_every,phase,budget_factor,budget_keep_fraction,"
    "frames_in,kept,processed,lost,ate_rmse_m,ate_pairs,ate_note,slam_s,wall_s";

/// results.csv written a row at a time (flushed after each), so that an interrupted evaluation
/// keeps the runs it finished.
class GateEvalCsvWriter {
 public:
  /// Creates the file and writes the header. Throws std::runtime_error naming the file.
  explicit GateEvalCsvWriter(std::string path);
  /// Appends one row and flushes. Throws std::runtime_error naming the file.
  void write(const GateEvalRow& row);
  /// Closes the file. Throws std::runtime_error naming the file when the close fails.
  void close();
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
};

/// The whole results.csv at once.
void write_gate_eval_csv(const std::string& path, const std::vector<GateEvalRow>& rows);

/// table.md's text: a heading with `title`, then per stream a section with one table row per keep
/// fraction and gate, then the runs without an ATE and why.
[[nodiscard]] std::string gate_eval_table_markdown(const std::vector<GateEvalRow>& rows,
                                                   const std::string& title);
void write_gate_eval_table(const std::string& path,
                           const std::vector<GateEvalRow>& rows,
                           const std::string& title);

/// plot.png: one panel per stream, ATE against the kept fraction (kept / frames in): throttle
/// phases as grey dots, the throttle median as a black line, each gate as a coloured line (filled
/// at the budget, hollow at nearby budgets), every frame as a dashed horizontal line.
void write_gate_eval_plot(const std::string& path,
                          const std::vector<GateEvalRow>& rows,
                          const std::string& title);

/// The file names of an evaluation's folder.
struct GateEvalPaths {
  std::string dir;
  std::string results_csv;  ///< dir/results.csv
  std::string table_md;     ///< dir/table.md
  std::string plot_png;     ///< dir/plot.png
  [[nodiscard]] static GateEvalPaths in(const std::string& dir);
};

}  // namespace slamadapt::runtime
