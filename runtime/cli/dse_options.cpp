// The flags of `slamadapt dse` and the output flags it shares with `dse-report` (dse_args.hpp).
#include <string>

#include "dse_args.hpp"
#include "number_option.hpp"

namespace slamadapt::cli {

void add_time_budget(CLI::App* cmd, double& target) {
  cmd->add_option_function<std::string>(
         "--time-budget",
         [&target](const std::string& text) {
           try {
             target = parse_duration_s(text, "--time-budget");
           } catch (const std::invalid_argument& e) {
             throw CLI::ValidationError(e.what());
           }
         },
         "start no sample after this long (90s, 30m, 1.5h); the front is written from the "
         "samples done, a run again with the same -o resumes the rest")
      ->default_str("none");
}

void add_dse_options(CLI::App* cmd, DseArgs& a) {
  cmd->add_option("--space", a.space, "parameter-space YAML (docs/dse.md)")->required();
  cmd->add_option("--source", a.source, "dataset source string, e.g. tum:PATH")->required();
  add_number(cmd, "--budget", a.budget, NumberRule::integer_from(1),
             "total number of samples (over all shards)")
      ->required();
  cmd->add_option("-o,--out", a.out, "output folder (samples.csv is resumed if present)")->required();
  cmd->add_option("--sampler", a.sampler, "random (the paper) or refine (local search on the front)");
  add_number(cmd, "--workers", a.workers, NumberRule::integer_from(1), "parallel worker processes");
  cmd->add_option("--shard", a.shard, "run only ids with id % n == i");
  add_number(cmd, "--seed", a.seed, NumberRule::integer_from(0), "sampler seed");
  add_number(cmd, "--max-frames", a.max_frames, NumberRule::integer_from(0),
             "use the first N frames (0 = all)");
  add_number(cmd, "--cpu-power-w", a.cpu_power_w, NumberRule::non_negative(),
             "energy model: watts per busy core");
  add_number(cmd, "--max-lost-fraction", a.max_lost_fraction, NumberRule::in(0.0, 1.0),
             "a sample losing track on more of its frames fails");
  add_number(cmd, "--sample-timeout", a.sample_timeout_s, NumberRule::non_negative(),
             "seconds before a sample is killed (0 = none)");
  add_number(cmd, "--refine-initial", a.initial_fraction, NumberRule::in(0.0, 1.0),
             "refine: fraction of the budget sampled at random first");
  add_number(cmd, "--refine-step", a.step, NumberRule::positive(),
             "refine: perturbation, fraction of a range");
  cmd->add_option("--time-clock", a.time_clock,
                  "clock of the time objective: cpu (process CPU time; default) or wall")
      ->default_val("cpu");
  cmd->add_flag("--in-process", a.in_process, "run samples in this process (no workers)");
  cmd->add_option("--reference", a.reference,
                  "what each sample's error is measured against: auto (the pipeline's defaults at "
                  "every frame, run first: no motion capture needed) or a TUM trajectory FILE")
      ->default_str("the source's ground truth");
  cmd->add_flag("--no-progress", a.no_progress, "no progress bar");
  add_time_budget(cmd, a.time_budget_s);
}

void add_output_options(CLI::App* cmd, OutputArgs& o) {
  cmd->add_option("--objectives", o.objectives, "minimised: any of ate,time,memory,energy")
      ->default_val("ate,time");
  cmd->add_option("--bound-statistic", o.bound_statistic,
                  "MS bound: window (a quantile over the short windows a sample tracked, in the "
                  "switcher's statistic) or a whole-stream max|mean|p50|p95|p99")
      ->default_val("window");
  cmd->add_option("--window-statistic", o.window_statistic,
                  "window bounds: the run-time statistic, raw or qQwN (must be the run's "
                  "--switch-statistic/--switch-quantile/--switch-window)")
      ->default_val(o.window_statistic);
  cmd->add_option("--window-stride", o.window_stride,
                  "window bounds: kept (each kept frame against the previous kept one) or "
                  "consecutive (against the input frame before it); must be the run's "
                  "--switch-stride")
      ->default_val(o.window_stride);
  add_number(cmd, "--bound-quantile", o.bound_quantile, NumberRule{0.0, 1.0, true},
             "window bounds: quantile over the tracked windows");
  add_number(cmd, "--window-s", o.window_s, NumberRule::positive(),
             "window length, s of stream time (dse: how the samples are cut; dse-report: what "
             "they were cut at)");
  add_number(cmd, "--window-target-m", o.window_target_m, NumberRule::positive(),
             "a window is tracked when no frame is lost and its RPE is within this (m)...");
  add_number(cmd, "--window-target-deg", o.window_target_deg, NumberRule::positive(),
             "...and this (deg)");
  cmd->add_option("--bound-intensity", o.bound_intensity,
                  "intensity measure of the MS bound: intensity_kl|emd|windowed|exposure")
      ->default_val("intensity_kl");
  cmd->add_option("--bound-depth", o.bound_depth, "depth measure of the MS bound")
      ->default_val("depth_kl");
  cmd->add_option("--pipeline", o.pipeline, "SLAM pipeline (slamadapt::slam::make_pipeline name)")
      ->default_val(std::string(slam::kDefaultPipeline));
}

}  // namespace slamadapt::cli
