// What a run leaves in its output folder (`slamadapt run --out DIR`), written while it runs:
//
//   trajectory.txt   estimated poses of processed frames, TUM format (t tx ty tz qx qy qz qw)
//   groundtruth.txt  ground truth of the same frames when the source has it (TUM format)
//   frames.csv       one row per frame that reached the runtime (columns: kFramesCsvHeader)
//   events.jsonl     one JSON object per adaptation event
//   summary.json     frames in / kept / dropped by reason, switches, ATE/RPE, time per frame, energy
//   plot.png         divergence timeline with thresholds, kept/dropped frames and profile bands
//
// RunRecorder is a RuntimeObserver: it streams rows to the files as they come, holding back only
// the rows of kept frames whose pose has not arrived yet (at most the frames in flight), so memory
// stays flat over a long run. finish() flushes and closes; the plot is drawn afterwards from
// frames.csv, so nothing per frame is kept in memory for it either.
//
// Files are written in whole lines and flushed at least every kRecorderFlushPeriodS (events at
// once), so a killed run (SIGKILL, power) loses at most that much and every file still parses.
// Every write and close is checked (OutputFile): write_errors() names each file that failed.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "slamadapt/runtime/core/events.hpp"
#include "slamadapt/base/folder_lock.hpp"
#include "slamadapt/base/output_file.hpp"
#include "slamadapt/runtime/core/runtime.hpp"

namespace slamadapt::runtime {

/// Column names of frames.csv, in order.
inline constexpr const char* kFramesCsvHeader =
    "sequence,index,t_s,delta_i,delta_d,delta_i_consecutive,delta_d_consecutive,tau_i,tau_d,"
    "battery_soc,decision,reason,gate_reason,profile,decision_latency_ms,gate_work_ms,"
    "pose_status,slam_ms,pose_latency_ms,energy_j,gate_measure,gate_tau,keep_fraction,"
    "inlier_fraction,residual_m,switch_stat_i,switch_stat_d,bound_i,bound_d";

/// The longest a complete row, pose or event waits in memory before it is written out, seconds.
inline constexpr double kRecorderFlushPeriodS = 0.25;

struct RunOutputPaths {
  std::string dir;
  std::string trajectory;
  std::string groundtruth;
  std::string frames_csv;
  std::string events_jsonl;
  std::string summary_json;
  std::string plot_png;
  /// The usual file names inside `dir`.
  [[nodiscard]] static RunOutputPaths in(const std::string& dir);
};

class RunRecorder final : public RuntimeObserver {
 public:
  /// Creates `paths.dir` if needed, locks it (base/folder_lock.hpp: a second run into the same
  /// folder is refused while this one lives), removes what an earlier run left that this one may
  /// not rewrite (summary.json, plot.png), and opens the files. Throws
  /// std::runtime_error naming the folder or the file that cannot be written.
  explicit RunRecorder(RunOutputPaths paths);
  ~RunRecorder() override;

  void on_decision(const FrameDecision& d) override;
  void on_pose(const FramePose& p) override;
  void on_event(const AdaptationEvent& e) override;
  void on_state(const RuntimeState& s) override;

  /// Writes the rows still held back and closes the files. Call after Runtime::stop().
  void finish();
  /// One message per file that failed to write or close ("<path>: write failed: ..."); empty when
  /// every file is complete. Complete only after finish().
  [[nodiscard]] std::vector<std::string> write_errors() const;

  [[nodiscard]] const RunOutputPaths& paths() const { return paths_; }
  [[nodiscard]] std::uint64_t rows_written() const;
  [[nodiscard]] std::uint64_t poses_written() const;
  [[nodiscard]] std::uint64_t ground_truth_written() const;
  /// Peak number of rows held back waiting for their pose (bounded by the frames in flight).
  [[nodiscard]] std::size_t peak_pending_rows() const;
  /// The latest state the runtime published (for progress lines).
  [[nodiscard]] RuntimeState last_state() const;

 private:
  struct Row {
    FrameDecision decision;
    DecisionReason gate_reason = DecisionReason::kBelowThreshold;
    bool complete = false;
    bool has_pose = false;
    PoseStatus pose_status = PoseStatus::kOk;
    double slam_ms = kNotComputed;
    double pose_latency_ms = kNotComputed;
    double energy_j = kNotComputed;
    double inlier_fraction = kNotComputed;
    double residual_m = kNotComputed;
  };
  void flush_complete_rows();
  void write_row(const Row& row);
  void flush_files_if_due();

  RunOutputPaths paths_;
  mutable std::mutex mutex_;
  std::unique_ptr<FolderLock> lock_;  ///< first: held until every file is closed
  std::unique_ptr<OutputFile> trajectory_, groundtruth_, frames_, events_;
  std::int64_t last_flush_ns_ = 0;
  std::deque<Row> pending_;
  std::uint64_t rows_ = 0, poses_ = 0, gt_ = 0;
  std::size_t peak_pending_ = 0;
  RuntimeState last_state_;
  bool finished_ = false;
};

/// Trajectory accuracy of a run (when ground truth exists).
struct AccuracyResult {
  bool available = false;
  std::string why_not;       ///< when !available: e.g. "no ground truth", "2 poses: need 3"
  std::size_t ate_pairs = 0;
  double ate_rmse_m = 0.0;
  double ate_mean_m = 0.0;
  double ate_max_m = 0.0;
  std::size_t rpe_pairs = 0;
  double rpe_rmse_m = 0.0;    ///< translational RPE over consecutive processed frames
  double rpe_rot_rmse_deg = 0.0;
};

/// ATE (TUM evaluate_ate.py rule) and RPE (delta 1 frame) of trajectory.txt against
/// groundtruth.txt. Never throws: a missing or too short trajectory gives available == false.
[[nodiscard]] AccuracyResult evaluate_accuracy(const RunOutputPaths& paths);

/// summary.json's `format_version`: 1 = the layout of docs/runtime.md (counters, profiles, time,
/// energy, accuracy, and from `slamadapt run` the tracking and traces members).
inline constexpr int kSummaryFormatVersion = 1;

/// Writes summary.json. `extra` is a JSON object text merged at the top level ("" for none), e.g.
/// the source and the command line. Throws std::runtime_error when the file cannot be written.
void write_summary_json(const std::string& path, const RunSummary& summary,
                        const AccuracyResult& accuracy, const std::vector<profiles::Profile>& profiles,
                        const std::string& extra_json_object = {});

/// The summary as JSON text (what write_summary_json writes).
[[nodiscard]] std::string summary_json_text(const RunSummary& summary,
                                            const AccuracyResult& accuracy,
                                            const std::vector<profiles::Profile>& profiles,
                                            const std::string& extra_json_object = {});

struct PlotOptions {
  int width_px = 1400;
  int height_px = 800;
  std::string title;  ///< e.g. the source string
  /// The top panel's label: what delta_i is (the runtime's intensity measure).
  std::string intensity_label = "intensity divergence delta_I (nats)";
  /// The run's events.jsonl: profile switches are drawn as vertical lines labelled with the new
  /// profile and the reason ("" = none drawn).
  std::string events_jsonl;
};

/// Draws the run's timeline from frames.csv into a PNG: delta_I and delta_D against time (top and
/// middle panels) with the thresholds tau (dashed), the switcher's statistic s (solid dark line)
/// and the active profile's MS bound (red steps), kept frames as filled dots, dropped frames as
/// small grey dots, SLAM-queue drops as red crosses, the active profile as coloured bands with a
/// legend, and each profile switch of `options.events_jsonl` as a vertical line (red: up, on a
/// bound exceeded; green: down, calm; grey: other) labelled "-> profile (reason)". The bottom panel
/// holds the battery's state of charge, the fraction of frames kept over the last second, the
/// budget gate's keep fraction (budget mode) and tracking loss. Throws std::runtime_error when the
/// CSV or the events cannot be read or the PNG not written.
void write_divergence_plot(const std::string& frames_csv, const std::string& png_path,
                           const PlotOptions& options = {});

}  // namespace slamadapt::runtime
