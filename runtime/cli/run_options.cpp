// `slamadapt run`'s flags, each mapped onto RunArgs (most onto its runtime::RunRequest). Names
// are parsed by the library's parsers beside their types, so a bad name reads the same here and
// in the library; numbers by the one strict parser (number_option.hpp).
#include <optional>
#include <stdexcept>
#include <string>

#include "number_option.hpp"
#include "slamadapt/base/threads.hpp"
#include "run_args.hpp"
#include "run_demo.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/runtime.hpp"

namespace slamadapt::cli {
namespace {

using runtime::RuntimeOptions;

inline constexpr const char* kIntensityMeasureNames =
    "intensity_kl, emd, windowed, exposure, photometric, geometric, flow or align";

std::optional<runtime::Measure> parse_intensity_measure(std::string_view name) {
  const auto m = runtime::parse_measure(name);
  if (m == runtime::Measure::kDepthKl) return std::nullopt;
  return m;
}

/// "MIN" or "MIN:MAX" for a threshold range, nats.
CLI::Option* add_range(CLI::App* cmd, const std::string& name,
                       std::optional<runtime::ThresholdRange>& target, const std::string& help) {
  return cmd->add_option_function<std::string>(
      name,
      [&target, name](const std::string& text) {
        const auto colon = text.find(':');
        const std::string what = name + " '" + text + "' (MIN or MIN:MAX, nats):";
        try {
          runtime::ThresholdRange r;
          r.min = parse_number(text.substr(0, colon), what + " MIN", NumberRule::non_negative());
          r.max = colon == std::string::npos
                      ? r.min
                      : parse_number(text.substr(colon + 1), what + " MAX", NumberRule::non_negative());
          if (r.max < r.min) throw std::invalid_argument(what + " MAX is below MIN");
          target = r;
        } catch (const std::invalid_argument& e) {
          throw CLI::ValidationError(e.what());
        }
      },
      help)
      ->type_name("TEXT");
}

/// --gate SPEC, checked by the library's spec parser when given ("--gate: ..." on a bad one).
CLI::Option* add_gate(CLI::App* cmd, std::optional<std::string>& target, const std::string& help) {
  return cmd->add_option_function<std::string>(
      "--gate",
      [&target](const std::string& text) {
        try {
          RuntimeOptions scratch;
          runtime::apply_gate_spec(text, scratch);
        } catch (const std::invalid_argument& e) {
          throw CLI::ValidationError(std::string("--gate: ") + e.what());
        }
        target = text;
      },
      help);
}

/// --source .. --max-frames: where frames come from and where outputs go, targets.
void add_io_options(CLI::App* cmd, RunArgs& a) {
  runtime::RunRequest& r = a.request;
  const RuntimeOptions defaults;
  cmd->add_option("--source", a.source,
                  "Frame source: tum:PATH, icl:PATH, synthetic:PRESET?seed=N, openni2:DEVICE, or "
                  "a plain TUM-layout folder (docs/sources.md)")
      ->default_str(std::string("the demo: ") + std::string(runtime::kDefaultSourceUri) +
                    " with the demo's battery, gate, measure and switcher defaults (each shown "
                    "as 'demo:'; docs/runtime.md)")
      ->check(non_empty());
  cmd->add_option("--profiles", a.profiles,
                  "Profile file or folder ('none': one profile with the pipeline's defaults)")
      ->default_str("the shipped profiles for the pipeline")
      ->check(non_empty());
  cmd->add_flag("--profiles-strict", r.profiles_strict,
                "Refuse a profile file made for another camera, or one that does not say which "
                "(default: warn on the console and in events.jsonl, and run)");
  cmd->add_option("--pipeline", a.pipeline, "SLAM pipeline name");
  cmd->add_option("--battery", a.battery,
                  "sim[:capacity_j=..,initial=..,idle_w=..,processing_w=..] | fixed:LEVEL | "
                  "sysfs[:FOLDER] | script:FILE.csv | dds | dds-px4 (from the DDS battery topic; "
                  "needs --dds)")
      ->default_str(std::string("sim; without --source: ") + kDemoBattery)
      ->check(non_empty());
  add_number(cmd, "--target-ate", r.target_ate_m, NumberRule::positive(),
             "Application's maximum ATE, metres")
      ->default_str("none");
  add_number(cmd, "--frame-budget-ms", r.frame_budget_ms, NumberRule::positive(),
             "Maximum SLAM time per frame, ms")
      ->default_str("none");
  cmd->add_flag("--realtime", r.realtime,
                "Play recorded data at its recorded rate; frames the runtime cannot take are dropped "
                "(default: as fast as consumed, nothing dropped for lack of room)");
  add_number(cmd, "--speed", a.speed, NumberRule::positive(), "Real-time playback speed factor");
  cmd->add_option("-o,--out,--output", a.out,
                  "Folder for trajectory, frames.csv, events.jsonl, summary.json, plot.png "
                  "(--output: old spelling)")
      ->default_str("none")
      ->check(non_empty());
  cmd->add_option("--map", a.map_ply,
                  "Write the fused map at the end of the run as a PLY point cloud (the pipeline's "
                  "export_map; kinfu: TSDF surface points with normals and grey)")
      ->default_str("none")
      ->check(non_empty());
  add_number(cmd, "--max-frames", a.max_frames, NumberRule::integer_from(0),
             "Stop after this many source frames (0 = all)");
}

/// --gate .. --backlog-weight: the frame gate.
void add_gate_options(CLI::App* cmd, RunArgs& a) {
  runtime::RunRequest& r = a.request;
  const RuntimeOptions defaults;
  add_gate(cmd, r.gate,
                  "divergence | every | fixed:K[:P] (keep 1 in K from frame P) | "
                  "budget[:M1+M2][@path][@guard] (hold --keep-fraction with motion measures; "
                  "budget alone = budget:align@path; @path: measures frame to frame, added up; "
                  "@guard: SLAM's tracking quality forces keeps)")
      ->default_str(std::string("divergence, or budget with --keep-fraction / --max-slam-fps, or the "
                                "profile file's run: gate; demo: ") +
                    kDemoGate);
  add_number(cmd, "--keep-fraction", r.keep_fraction, NumberRule{0.0, 1.0, true},
             "Budget gate: keep this fraction of the frames (implies --gate budget)")
      ->default_str(format_number(defaults.gate.budget.keep_fraction));
  add_number(cmd, "--max-slam-fps", r.max_slam_fps, NumberRule::positive(),
             "Budget gate: at most this many SLAM frames per second of stream (implies --gate "
             "budget)")
      ->default_str("none");
  add_range(cmd, "--tau-i", r.tau_intensity, "Intensity threshold range MIN[:MAX], nats")
      ->default_str(format_number(defaults.gate.tau_min_intensity) + ":" +
                    format_number(defaults.gate.tau_max_intensity));
  add_range(cmd, "--tau-d", r.tau_depth, "Depth threshold range MIN[:MAX], nats")
      ->default_str(format_number(defaults.gate.tau_min_depth) + ":" +
                    format_number(defaults.gate.tau_max_depth));
  add_choice(cmd, "--law", r.law, policies::parse_threshold_law, policies::kThresholdLawNames,
             "Threshold law of the battery: power | linear | constant")
      ->default_str("power");
  add_number(cmd, "--gamma", r.gamma, NumberRule::positive(), "Exponent of the power law")
      ->default_str(format_number(defaults.gate.gamma));
  add_number(cmd, "--kappa", r.kappa, NumberRule{0.0, 1.0, true},
             "Cap: tau <= kappa * active profile's MS bound")
      ->default_str(format_number(defaults.gate.kappa));
  add_number(cmd, "--max-gap", r.max_gap_s, NumberRule::positive(),
             "Keep a frame when this long passed since the last kept one, s")
      ->default_str(format_number(defaults.gate.max_gap_s));
  add_number(cmd, "--backlog-weight", r.backlog_weight, NumberRule::non_negative(),
             "Threshold pressure per unit of SLAM backlog")
      ->default_str(format_number(defaults.gate.backlog_weight));
}

/// --no-switching .. --intensity-measure: the profile switcher.
void add_switcher_options(CLI::App* cmd, RunArgs& a) {
  runtime::RunRequest& r = a.request;
  const RuntimeOptions defaults;
  cmd->add_flag_callback("--no-switching", [&r] { r.switching = false; },
                         "Keep the initial profile (commands still apply)");
  add_choice(cmd, "--switch-statistic", r.statistic, policies::parse_divergence_statistic,
             policies::kDivergenceStatisticNames,
                  "Divergence statistic compared with the profiles' bounds: raw | quantile (of "
                  "the last --switch-window kept frames); must be the profile file's")
      ->default_str("quantile");
  add_number(cmd, "--switch-window", r.switch_window, NumberRule::integer_in(1, 64),
             "Kept frames the quantile statistic looks at")
      ->default_str(std::to_string(defaults.switcher.window_frames));
  add_number(cmd, "--switch-quantile", r.switch_quantile, NumberRule{0.0, 1.0, true},
             "Quantile of the statistic (nearest rank), in (0, 1]")
      ->default_str(format_number(defaults.switcher.quantile));
  add_choice(cmd, "--switch-cost", r.switch_cost, policies::parse_cost_metric,
             policies::kCostMetricNames,
                  "What makes a profile cheaper: time (time_per_frame_ms, per processed frame) | "
                  "energy (energy_j_per_frame, per input frame: counts a profile's keep_fraction)")
      ->default_str("time, or the profile file's run: switch_cost");
  add_choice(cmd, "--switch-stride", r.switch_stride, policies::parse_divergence_stride,
             policies::kDivergenceStrideNames,
                  "What a kept frame's divergence is taken against: kept (the previous kept "
                  "frame) | consecutive (the previous input frame)")
      ->default_str("kept");
  add_number(cmd, "--min-dwell", r.min_dwell_s, NumberRule::non_negative(),
             "Minimum time between switches, s")
      ->default_str(format_number(defaults.switcher.min_dwell_s));
  add_number(cmd, "--down-dwell", r.down_dwell_s, NumberRule::non_negative(),
             "Calm time before switching down, s")
      ->default_str(format_number(defaults.switcher.down_dwell_s) +
                    "; demo: " + format_number(kDemoDownDwellS) + "; or the profile file's run:");
  add_number(cmd, "--down-margin", r.down_margin, NumberRule{0.0, 1.0, true},
             "Calm means s <= margin * cheaper bound")
      ->default_str(format_number(defaults.switcher.down_margin) +
                    "; demo: " + format_number(kDemoDownMargin) + "; or the profile file's run:");
  cmd->add_option("--initial-profile", r.initial_profile, "Profile to start with")
      ->default_str("the cheapest eligible");
  add_choice(cmd, "--intensity-measure", r.intensity_measure, parse_intensity_measure,
             kIntensityMeasureNames,
                  "Intensity measure of the divergence gate and the switcher: intensity_kl, exposure, emd, windowed; or a motion measure (photometric, geometric, flow, align) for fixed thresholds in its own units")
      ->default_str(std::string("intensity_kl; demo: ") + std::string(runtime::to_string(kDemoMeasure)));
}

/// --watchdog .. --no-plot: faults, queues, pipeline parameters, DDS, the report.
void add_runtime_options(CLI::App* cmd, RunArgs& a) {
  runtime::RunRequest& r = a.request;
  const RuntimeOptions defaults;
  add_number(cmd, "--watchdog", r.watchdog_s, NumberRule::positive(), "SLAM stall timeout, s")
      ->default_str(format_number(defaults.slam_watchdog_timeout_s));
  add_choice(cmd, "--on-fault", r.on_fault, runtime::parse_fault_policy, runtime::kFaultPolicyNames,
             "restart | stop")
      ->default_str("restart");
  add_number(cmd, "--input-queue", r.input_queue, NumberRule::integer_from(1),
             "Input queue capacity, frames")
      ->default_str(std::to_string(defaults.input_queue_capacity));
  add_number(cmd, "--slam-queue", r.slam_queue, NumberRule::integer_from(1),
             "SLAM queue capacity, frames")
      ->default_str(std::to_string(defaults.slam_queue_capacity));
  add_number(cmd, "--max-stamp-step", r.max_stamp_step_s, NumberRule::positive(),
             "A stamp step longer than this is a jump, s: reported in events, not waited for "
             "under --realtime, not charged to the battery")
      ->default_str(format_number(defaults.max_stamp_step_s));
  cmd->add_option("--set", a.set, "Pipeline parameter for every profile, NAME=VALUE (repeatable)");
  add_number(cmd, "--threads", a.threads, NumberRule::integer_in(0, 64),
             "SLAM worker threads for every profile (0 = all cores; the pipeline's `threads` "
             "parameter, after --set)")
      ->default_str("each profile's (shipped: 1; default profile: 0)");
  cmd->add_option_function<std::string>(
         "--cpu-affinity",
         [&r](const std::string& text) {
           try {
             r.cpu_affinity = parse_cpu_affinity(text);
           } catch (const std::invalid_argument& e) {
             throw CLI::ValidationError(std::string("--cpu-affinity: ") + e.what());
           }
         },
         "CPUs of the runtime's sides, e.g. gate=0,slam=1-3: gate = gate stage, notifier, source "
         "and DDS threads; slam = SLAM thread and its workers")
      ->type_name("SPEC")
      ->default_str("unpinned");
  cmd->add_flag("--quiet", a.quiet, "No progress line");
  add_dds_options(cmd, a.dds, true, "runtime");
  cmd->add_flag("--dds-commands", a.dds_commands,
                "Take commands from DDS (pause, force a profile, targets); warns without "
                "--dds-security (default: every DDS command is answered 'disabled')");
  cmd->add_flag("--dds-no-commands", a.dds_no_commands,
                "Old spelling of the default: refuse every DDS command");
  cmd->add_option("--map-frame", a.map_frame, "DDS pose/odom/tf: the world's frame id")
      ->capture_default_str();
  cmd->add_option("--camera-frame", a.camera_frame, "DDS odom/tf: the camera's frame id")
      ->capture_default_str();
  cmd->add_flag("--no-plot", a.no_plot, "Do not draw plot.png");
}

}  // namespace

void add_run_options(CLI::App* cmd, RunArgs& a) {
  // In --help's order.
  add_io_options(cmd, a);
  add_gate_options(cmd, a);
  add_switcher_options(cmd, a);
  add_runtime_options(cmd, a);
}

}  // namespace slamadapt::cli
