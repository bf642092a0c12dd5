// What a run's frames.csv says over time, for the summary line, summary.json and plot.png:
// tracking loss (how many frames, when), the battery's state of charge and the budget (keep
// fraction, threshold) as traces, and the counts of frames kept by the gate versus processed.
// Read back from frames.csv after the run, so it costs the frame path nothing.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace slamadapt::runtime {

/// One row of frames.csv (the columns the summary and the plot use; NaN where a cell is empty).
struct FrameRow {
  double t_s = 0.0;
  double delta_i = 0.0, delta_d = 0.0, tau_i = 0.0, tau_d = 0.0;
  double battery_soc = 0.0;
  double keep_fraction = 0.0;  ///< NaN outside the budget gate
  /// The switcher's statistic and the active profile's MS bound (NaN when empty, or when the file
  /// predates these columns: they are optional).
  double switch_stat_i = NAN, switch_stat_d = NAN, bound_i = NAN, bound_d = NAN;
  std::string decision;        ///< "kept" = processed by SLAM (the frame's final fate)
  std::string reason;          ///< final reason ("slam_queue_full": the gate kept it, SLAM had no room)
  std::string gate_reason;
  std::string profile;
  std::string pose_status;     ///< "" when not processed; "ok", "degraded", "lost", "failed"

  [[nodiscard]] bool processed() const { return decision == "kept"; }
  /// Kept by the gate, whether or not SLAM then had room for it.
  [[nodiscard]] bool kept_by_gate() const { return processed() || reason == "slam_queue_full"; }
  /// SLAM reported the pose lost (as FrameCounters::tracking_lost counts it; a failed process() is
  /// a fault, counted apart).
  [[nodiscard]] bool lost() const { return pose_status == "lost"; }
};

/// Reads frames.csv (the header names the columns). Throws std::runtime_error naming the file and
/// line when it cannot be read, a column is missing or a row is short. Rows come back in file order.
[[nodiscard]] std::vector<FrameRow> read_frame_rows(const std::string& frames_csv);

/// A run of consecutive processed frames whose pose was lost.
struct LossSpan {
  double t_start_s = 0.0;  ///< stream time of the first lost frame
  double t_end_s = 0.0;    ///< of the last lost frame of the span
  std::size_t frames = 0;
};

/// A time series, at most `max_points` long (evenly thinned), times relative to the first frame.
struct Trace {
  std::vector<double> t_s;
  std::vector<double> value;
};

struct RunTraces {
  std::size_t frames = 0;         ///< rows of frames.csv
  std::size_t kept_by_gate = 0;
  std::size_t processed = 0;
  std::size_t lost = 0;           ///< processed frames with pose_status lost
  std::vector<LossSpan> loss_spans;
  Trace battery_soc;              ///< state of charge, [0, 1]
  Trace keep_fraction;            ///< the budget gate's target keep fraction (empty otherwise)
  Trace tau_i;                    ///< the intensity threshold (empty when never set)
};

/// Counts, loss spans and traces of `rows`; traces thinned to `max_points` each.
[[nodiscard]] RunTraces summarise_rows(const std::vector<FrameRow>& rows, std::size_t max_points = 200);

/// `"tracking": {...}, "traces": {...}` members as a JSON object text (for summary.json's extra).
[[nodiscard]] std::string run_traces_json(const RunTraces& traces);

/// One line for the run's printed summary: "tracking: lost 12 of 150 processed frames in 2 spans
/// (first at 3.20 s, longest 9 frames from 7.10 s)" or "tracking: never lost (150 processed frames)".
[[nodiscard]] std::string tracking_line(const RunTraces& traces);

}  // namespace slamadapt::runtime
