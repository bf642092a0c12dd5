// `slamadapt dse`'s and `dse-report`'s arguments; dse_options.cpp maps the flags onto them and
// cmd_dse.cpp runs them.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "slamadapt/profiles/dse_front.hpp"
#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/slam/factory.hpp"

namespace slamadapt::cli {

/// What the front, plots and report are made with (dse and dse-report).
struct OutputArgs {
  std::string objectives = "ate,time";
  /// The gate the samples ran under (the space's; dse-report --gate), for the front's run: section.
  std::string gate;
  std::string bound_statistic = "window";
  // Chosen by measurement: raw ranks window error best on fr1_rpy (docs/results-switching.md).
  std::string window_statistic = "raw";
  std::string window_stride = "kept";
  double bound_quantile = 0.9;
  double window_s = 1.0;
  double window_target_m = profiles::WindowTarget{}.max_rpe_m;
  double window_target_deg = profiles::WindowTarget{}.max_rpe_deg;
  std::string bound_intensity = "intensity_kl";
  std::string bound_depth = "depth_kl";
  std::string pipeline = std::string(slam::kDefaultPipeline);
  /// The camera of the recording (dse: from the source; dse-report: unknown), for the front.
  profiles::CameraInfo camera;
  /// The recording's difficulty in the front's measures (dse: measured; dse-report: unknown).
  profiles::DifficultyInfo difficulty;
};

struct DseArgs {
  std::string space;
  std::string source;
  std::int64_t budget = 0;
  std::string sampler = "random";
  int workers = 1;
  std::string out;
  std::string shard = "0/1";
  std::uint64_t seed = 1;
  std::int64_t max_frames = 0;
  double cpu_power_w = 2.0;
  double max_lost_fraction = 0.5;
  double sample_timeout_s = 0.0;
  double initial_fraction = 0.3;
  double step = 0.15;
  bool in_process = false;
  bool no_progress = false;
  std::string time_clock = "cpu";
  /// "" (the source's ground truth), "auto" or a TUM trajectory file: what errors are measured
  /// against (dse_reference.cpp).
  std::string reference;
  double time_budget_s = 0.0;  ///< --time-budget: no sample started after it (0: none)
  OutputArgs output;
};

/// `slamadapt dse` (and make-profiles): checks everything, runs the samples (resuming), writes the
/// front, report and plots into a.out.
void run_dse_command(const DseArgs& given);

/// --reference: makes the reference (auto) and points a.source's ground truth at it; returns what
/// the errors are measured against, for the provenance. Throws std::invalid_argument.
std::string apply_reference(DseArgs& a);

/// Opens the recording and checks that it has ground truth (throws DseError naming what is
/// wrong); sets output.camera and output.difficulty (in `intensity_measure` and depth_kl, over the
/// first max_frames frames); returns the source's description.
std::string probe_recording(const std::string& source, const std::string& intensity_measure,
                            std::optional<std::int64_t> max_frames, OutputArgs& output);

/// Adds `dse`'s own flags (space, source, sampler, workers, sample runs; not the output flags) to
/// `cmd`, each filling `args` (which must outlive the parse).
void add_dse_options(CLI::App* cmd, DseArgs& args);

/// --time-budget DURATION ("30m", "90s", "1.5h", seconds) into `target`.
void add_time_budget(CLI::App* cmd, double& target);

/// Adds the flags of the front, plots and report (shared by dse and dse-report) to `cmd`.
void add_output_options(CLI::App* cmd, OutputArgs& args);

}  // namespace slamadapt::cli
