// `slamadapt run`: the product. A frame source goes through the runtime (divergence, battery-aware
// frame gate, profile switching) into a SLAM pipeline; a short summary is printed and, with --out,
// the run's files are written (see runtime/outputs.hpp and docs/runtime.md).
//
//   slamadapt run                                     the demo (run_demo.hpp): alternating scene
//   slamadapt run --source tum:/data/fr1_rpy --realtime --out run1
//   slamadapt run --gate fixed:3 --no-switching ...   the comparison modes of docs/results-fr1_rpy.md
//
// SIGINT (Ctrl-C), SIGTERM and SIGHUP end the run cleanly: the source stops, queued frames are
// drained, every output is written, and the exit code is as for a run that ended by itself. A second
// signal kills the program. A file that cannot be written is named and the exit code is 1.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "dds_options.hpp"
#include "number_option.hpp"
#include "run_demo.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/energy_meter.hpp"
#include "slamadapt/runtime/dds/dds_runtime.hpp"
#include "slamadapt/runtime/core/output_file.hpp"
#include "slamadapt/runtime/core/outputs.hpp"
#include "slamadapt/runtime/core/run_traces.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/params.hpp"

namespace slamadapt::cli {
namespace {

namespace fs = std::filesystem;
using runtime::RuntimeOptions;

std::atomic<bool> g_interrupted{false};

/// The signals that stop a run cleanly: Ctrl-C, `kill` (systemd, docker stop), a closed terminal.
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void on_stop_signal(int signal_number) {
  g_interrupted.store(true);
  std::signal(signal_number, SIG_DFL);  // a second one ends the program at once
}

void handle_stop_signals(bool enable) {
  for (const int s : kStopSignals) std::signal(s, enable ? on_stop_signal : SIG_DFL);
}

/// Writes summary.json (atomically) and plot.png after the run (the recorder finished); the
/// recorder's file errors and these are returned, one message per file that failed.
std::vector<std::string> write_final_outputs(const runtime::RunRecorder& recorder,
                                             const std::string& summary_text,
                                             const runtime::PlotOptions* plot) {
  std::vector<std::string> errors = recorder.write_errors();
  try {
    runtime::write_file_atomically(recorder.paths().summary_json, summary_text);
  } catch (const std::exception& e) {
    errors.emplace_back(e.what());
  }
  if (plot != nullptr) {
    try {
      runtime::write_divergence_plot(recorder.paths().frames_csv, recorder.paths().plot_png, *plot);
    } catch (const std::exception& e) {
      errors.emplace_back(e.what());
    }
  }
  return errors;
}

struct RunArgs {
  std::string source;
  std::string profiles;
  std::string pipeline = std::string(slam::kDefaultPipeline);
  std::string battery;  ///< empty: "sim", or the demo's battery without --source
  // Numbers left unset keep the runtime's defaults (RuntimeOptions; shown by --help).
  std::optional<double> target_ate_m, frame_budget_ms;
  bool realtime = false;
  double speed = 1.0;
  std::string out;
  std::string map_ply;  ///< --map: the fused map at the end ("" = none)
  std::int64_t max_frames = 0;  ///< 0: all
  std::string gate;  ///< empty: divergence, or budget with --keep-fraction / --max-slam-fps
  std::optional<double> keep_fraction;
  std::optional<double> max_slam_fps;
  double stream_fps = 30.0;    ///< the source's nominal rate (set after opening it)
  std::string tau_i, tau_d;
  std::optional<double> gamma, kappa, max_gap_s, backlog_weight;
  std::string law;
  bool no_switching = false;
  std::string statistic;
  std::optional<int> switch_window;
  std::optional<double> switch_quantile;
  std::string switch_stride;
  std::string switch_cost;
  std::optional<double> min_dwell_s, down_dwell_s, down_margin;
  std::string initial_profile;
  std::string intensity_measure;
  std::optional<double> watchdog_s;
  std::optional<double> max_stamp_step_s;  ///< unset: the defaults of RuntimeOptions and SourceOptions
  std::string on_fault = "restart";
  std::optional<int> input_queue, slam_queue;
  std::vector<std::string> set;
  bool quiet = false;
  DdsCliOptions dds;            ///< --dds, --domain, --ns, --dds-config, --dds-security
  bool dds_commands = false;    ///< --dds-commands: take commands from DDS (opt-in)
  bool dds_no_commands = false;  ///< old spelling of the default (commands refused)
  std::string map_frame = "map", camera_frame = "camera";
  bool no_plot = false;
};

/// "MIN" or "MIN:MAX" for a threshold range, nats.
void parse_range(const std::string& text, const char* option, double& lo, double& hi) {
  if (text.empty()) return;
  const auto colon = text.find(':');
  const std::string what = std::string(option) + " '" + text + "' (MIN or MIN:MAX, nats):";
  lo = parse_number(text.substr(0, colon), what + " MIN", NumberRule::non_negative());
  hi = colon == std::string::npos
           ? lo
           : parse_number(text.substr(colon + 1), what + " MAX", NumberRule::non_negative());
  if (hi < lo) throw std::invalid_argument(what + " MAX is below MIN");
}

RuntimeOptions make_options(const RunArgs& a) {
  RuntimeOptions o;
  o.block_when_full = !a.realtime;
  // --keep-fraction / --max-slam-fps alone mean the budget gate.
  const bool budget_given = a.keep_fraction || a.max_slam_fps;
  try {
    apply_gate_spec(a.gate.empty() ? (budget_given ? "budget" : "divergence") : a.gate, o);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--gate: ") + e.what());
  }
  if (budget_given && o.gate.mode != policies::GateMode::kBudget) {
    throw std::invalid_argument("--keep-fraction / --max-slam-fps need the budget gate (--gate "
                                "budget[:MEASURES]), not '" + a.gate + "'");
  }
  if (a.keep_fraction) o.gate.budget.keep_fraction = *a.keep_fraction;
  // A budget the user states wins over the profiles' own keep fractions.
  if (budget_given) o.profile_keep_fractions = false;
  if (a.max_slam_fps) {
    if (a.keep_fraction) {
      throw std::invalid_argument("give --keep-fraction or --max-slam-fps, not both");
    }
    o.gate.budget.keep_fraction = policies::keep_fraction_for_rate(*a.max_slam_fps, a.stream_fps);
  }
  parse_range(a.tau_i, "--tau-i", o.gate.tau_min_intensity, o.gate.tau_max_intensity);
  parse_range(a.tau_d, "--tau-d", o.gate.tau_min_depth, o.gate.tau_max_depth);
  if (a.gamma) o.gate.gamma = *a.gamma;
  if (a.kappa) o.gate.kappa = *a.kappa;
  if (a.max_gap_s) o.gate.max_gap_s = *a.max_gap_s;
  if (a.backlog_weight) o.gate.backlog_weight = *a.backlog_weight;
  if (!a.law.empty()) {
    if (a.law == "power") o.gate.law = policies::ThresholdLaw::kPower;
    else if (a.law == "linear") o.gate.law = policies::ThresholdLaw::kLinear;
    else if (a.law == "constant") o.gate.law = policies::ThresholdLaw::kConstant;
    else throw std::invalid_argument("--law '" + a.law + "': expected power, linear or constant");
  }
  o.switching = !a.no_switching;
  if (a.statistic == "raw") {
    o.switcher.statistic = policies::DivergenceStatistic::kRaw;
  } else if (a.statistic == "quantile" || a.statistic.empty()) {
    o.switcher.statistic = policies::DivergenceStatistic::kWindowQuantile;
  } else {
    throw std::invalid_argument("--switch-statistic '" + a.statistic + "': expected raw or quantile");
  }
  if (a.switch_window) o.switcher.window_frames = *a.switch_window;
  if (a.switch_quantile) o.switcher.quantile = *a.switch_quantile;
  if (a.switch_cost == "energy") {
    o.switcher.cost = policies::CostMetric::kEnergyPerFrame;
  } else if (a.switch_cost == "time" || a.switch_cost.empty()) {
    o.switcher.cost = policies::CostMetric::kTimePerFrame;
  } else {
    throw std::invalid_argument("--switch-cost '" + a.switch_cost + "': expected time or energy");
  }
  if (!a.switch_stride.empty()) {
    const auto stride = policies::parse_divergence_stride(a.switch_stride);
    if (!stride) {
      throw std::invalid_argument("--switch-stride '" + a.switch_stride +
                                  "': expected kept or consecutive");
    }
    o.switcher_stride = *stride;
  }
  if (a.min_dwell_s) o.switcher.min_dwell_s = *a.min_dwell_s;
  if (a.down_dwell_s) o.switcher.down_dwell_s = *a.down_dwell_s;
  if (a.down_margin) o.switcher.down_margin = *a.down_margin;
  if (a.target_ate_m) o.targets.max_ate_m = *a.target_ate_m;
  if (a.frame_budget_ms) o.targets.frame_budget_ms = *a.frame_budget_ms;
  o.initial_profile = a.initial_profile;
  if (!a.intensity_measure.empty()) {
    const auto m = runtime::parse_measure(a.intensity_measure);
    if (!m || *m == runtime::Measure::kDepthKl) {
      throw std::invalid_argument("--intensity-measure '" + a.intensity_measure +
                                  "': expected intensity_kl, emd, windowed, exposure, photometric, geometric, flow or align");
    }
    o.intensity_measure = *m;
    o.divergence.measures.add(*m);
  }
  if (a.watchdog_s) o.slam_watchdog_timeout_s = *a.watchdog_s;
  if (a.max_stamp_step_s) o.max_stamp_step_s = *a.max_stamp_step_s;
  if (a.on_fault == "restart") {
    o.on_slam_fault = runtime::FaultPolicy::kRestartPipeline;
  } else if (a.on_fault == "stop") {
    o.on_slam_fault = runtime::FaultPolicy::kStop;
  } else {
    throw std::invalid_argument("--on-fault '" + a.on_fault + "': expected restart or stop");
  }
  if (a.input_queue) o.input_queue_capacity = std::size_t(*a.input_queue);
  if (a.slam_queue) o.slam_queue_capacity = std::size_t(*a.slam_queue);
  o.validate();
  return o;
}

/// The simulated battery's options from a "sim[:k=v,...]" spec, so that the energy model charged
/// per frame is the battery's own; defaults for any other battery.
policies::SimulatedBatteryOptions energy_model_of(const std::string& spec) {
  if (spec != "sim" && spec.rfind("sim:", 0) != 0) return {};
  return runtime::parse_simulated_battery(spec);
}

void print_summary(const RunArgs& a, const runtime::RunSummary& s,
                   const runtime::AccuracyResult& acc, const std::vector<profiles::Profile>& profs,
                   const std::string& profiles_from, bool default_profile) {
  const auto& c = s.counters;
  auto pct = [&](std::uint64_t n) { return c.frames_in ? 100.0 * double(n) / double(c.frames_in) : 0.0; };
  std::printf("slamadapt run: %s — %s%s\n", a.source.c_str(), std::string(to_string(s.stop_reason)).c_str(),
              s.stop_detail.empty() ? "" : (" (" + s.stop_detail + ")").c_str());
  std::printf("  frames: %llu in, %llu kept (%.1f%%), %llu processed; dropped: %llu below threshold, "
              "%llu input queue full, %llu SLAM queue full, %llu invalid, %llu fixed rate\n",
              (unsigned long long)c.frames_in, (unsigned long long)c.kept_by_gate,
              pct(c.kept_by_gate), (unsigned long long)c.processed,
              (unsigned long long)c.dropped_below_threshold,
              (unsigned long long)c.dropped_input_queue_full,
              (unsigned long long)c.dropped_slam_queue_full, (unsigned long long)c.dropped_invalid,
              (unsigned long long)c.dropped_fixed_rate);
  std::printf("  profiles (%s)%s:", profiles_from.c_str(),
              default_profile ? " — single profile 'default' = the pipeline's default parameters" : "");
  for (std::size_t i = 0; i < profs.size(); ++i) {
    std::printf(" %s %llu", profs[i].name.c_str(),
                (unsigned long long)(i < s.frames_per_profile.size() ? s.frames_per_profile[i] : 0));
  }
  std::printf(" frames; %llu switches; final %s\n", (unsigned long long)c.profile_switches,
              s.final_profile.c_str());
  std::printf("  time: %.2f s stream, %.2f s wall; SLAM %.1f ms/frame (p99 %.1f, total %.2f s); "
              "runtime gate work p50 %.3f ms, p99 %.3f ms\n",
              s.stream_duration_s, s.wall_duration_s, s.slam_ms.mean_ms, s.slam_ms.p99_ms,
              s.slam_ms.total_ms * 1e-3, s.gate_work_ms.p50_ms, s.gate_work_ms.p99_ms);
  const double used = std::isfinite(s.energy_used_j) ? s.energy_used_j : s.frame_energy_j;
  std::printf("  battery %s: %.1f J used (%.2f W over the stream), state of charge %.3f\n",
              s.battery.c_str(), used, s.stream_duration_s > 0 ? used / s.stream_duration_s : 0.0,
              s.final_state_of_charge);
  if (acc.available) {
    std::printf("  accuracy: ATE %.4f m RMSE over %zu poses", acc.ate_rmse_m, acc.ate_pairs);
    if (acc.rpe_pairs) std::printf(", RPE %.4f m / %.3f deg RMSE", acc.rpe_rmse_m, acc.rpe_rot_rmse_deg);
    std::printf("\n");
  } else if (!a.out.empty()) {
    std::printf("  accuracy: not available (%s)\n", acc.why_not.c_str());
  }
  if (c.slam_failures) {
    std::printf("  SLAM faults: %llu (%llu pipeline restarts)\n",
                (unsigned long long)c.slam_failures, (unsigned long long)s.pipeline_restarts);
  }
  if (!a.out.empty()) {
    std::printf("  outputs: %s/{trajectory.txt,groundtruth.txt,frames.csv,events.jsonl,summary.json%s}\n",
                a.out.c_str(), a.no_plot ? "" : ",plot.png");
  } else {
    std::printf("  (use --out DIR for the trajectory, per-frame CSV, events, summary and plot)\n");
  }
}

/// Throttled progress line on stderr, only when stderr is a terminal.
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO) == 1) {}
  void update(const runtime::RuntimeState& s) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(250)) return;
    last_ = now;
    std::fprintf(stderr, "\r  t %.1f s | in %llu kept %llu processed %llu | profile %s | tau_I %.3f | "
                 "battery %.2f%s   ",
                 std::isfinite(s.t_s) ? s.t_s : 0.0, (unsigned long long)s.counters.frames_in,
                 (unsigned long long)s.counters.kept_by_gate,
                 (unsigned long long)s.counters.processed, s.active_profile.c_str(),
                 std::isfinite(s.tau_I) ? s.tau_I : 0.0,
                 std::isfinite(s.battery_soc) ? s.battery_soc : 0.0, s.paused ? " | paused" : "");
    dirty_ = true;
  }
  void done() {
    if (dirty_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
  bool dirty_ = false;
  std::chrono::steady_clock::time_point last_{};
};

// make_options with what the profile file's `run:` section says for each option the user did not
// give: the gate its profiles were measured with (unless any gate option was given: --gate,
// --keep-fraction, --max-slam-fps, --tau-i, --tau-d), the switch cost, the down margin and dwell.
RuntimeOptions make_options_with_file(RunArgs& a, const profiles::LoadedProfiles& loaded) {
  const profiles::RunSettings& f = loaded.run;
  const bool gate_given = !a.gate.empty() || a.keep_fraction || a.max_slam_fps ||
                          !a.tau_i.empty() || !a.tau_d.empty();
  const bool take_gate = !gate_given && !f.gate.empty();
  if (take_gate) a.gate = f.gate;
  if (a.switch_cost.empty()) a.switch_cost = f.switch_cost;
  if (!a.down_margin) a.down_margin = f.down_margin;
  if (!a.down_dwell_s) a.down_dwell_s = f.down_dwell_s;
  try {
    return make_options(a);
  } catch (const std::invalid_argument& e) {
    if (!take_gate) throw;
    throw std::invalid_argument(loaded.from + ": run.gate '" + f.gate + "': " + e.what());
  }
}

void run(RunArgs a) {
  if (a.source.empty()) {  // the demo (run_demo.hpp)
    std::printf("slamadapt run: no --source: the demo, i.e. %s\n",
                apply_demo_defaults(a.source, a.battery, a.gate, a.intensity_measure,
                                    a.down_margin, a.down_dwell_s).c_str());
  }
  if (a.battery.empty()) a.battery = "sim";
  (void)make_options(a);  // bad options are refused before the source is opened

  runtime::SourceOptions so;
  so.playback = a.realtime ? runtime::PlaybackMode::kRealTime : runtime::PlaybackMode::kAsFastAsConsumed;
  so.speed = a.speed;
  if (a.max_stamp_step_s) so.max_realtime_gap_s = *a.max_stamp_step_s;
  so.load_colour = false;  // the runtime and the built-in SLAM use intensity and depth only
  if (a.max_frames > 0) so.max_frames = a.max_frames;
  std::unique_ptr<runtime::FrameSource> source = runtime::open_source(a.source, so);
  if (source->info().nominal_rate_hz > 0.0) a.stream_fps = source->info().nominal_rate_hz;

  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline(a.pipeline);
  profiles::LoadedProfiles loaded = profiles::load_profiles(
      a.profiles, {pipeline->name(), pipeline->describe_params()},
      source->info().uri.empty() ? a.source : source->info().uri);  // a plain folder is tum:
  for (const auto& w : loaded.warnings) {
    std::fprintf(stderr, "slamadapt run: %s\n", w.to_string().c_str());
  }
  RuntimeOptions options = make_options_with_file(a, loaded);
  // The bounds mean something only in the measure, stride and statistic they were measured in: a
  // run takes the file's intensity measure, stride and statistic unless told otherwise, and is
  // refused when told otherwise.
  if (a.intensity_measure.empty()) {
    // The file's intensity measure, when it names one of ours, unless --intensity-measure says
    // otherwise (e.g. the alternating scene's shipped file is in `align`).
    const auto m = runtime::parse_measure(loaded.divergence.intensity);
    if (m && *m != runtime::Measure::kDepthKl) {
      options.intensity_measure = *m;
      options.divergence.measures.add(*m);
    }
  }
  if (const auto spec = loaded.divergence.statistic_spec()) {
    if (a.statistic.empty()) options.switcher.statistic = spec->statistic;
    if (!a.switch_window) options.switcher.window_frames = spec->window_frames;
    if (!a.switch_quantile) options.switcher.quantile = spec->quantile;
    if (a.switch_stride.empty()) {
      if (const auto stride = policies::parse_divergence_stride(loaded.divergence.stride)) {
        options.switcher_stride = *stride;
      }
    }
  }
  if (const std::string mismatch = profiles::divergence_mismatch(
          loaded.divergence, runtime::run_divergence(options), loaded.from);
      !mismatch.empty()) {
    throw std::invalid_argument(mismatch +
                                " (match it with --intensity-measure / --switch-stride / "
                                "--switch-statistic / --switch-window / --switch-quantile, or give "
                                "--profiles none)");
  }
  const bool default_profile = loaded.profiles.empty();  // --set below may add one
  if (!a.set.empty()) {
    const auto desc = pipeline->describe_params();
    if (loaded.profiles.empty()) {
      profiles::Profile p;
      p.name = "default";
      p.ms_bound = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
      loaded.profiles.push_back(p);
    }
    for (const auto& assignment : a.set) {
      const auto [name, value] = slam::parse_param_assignment(desc, assignment);
      for (auto& p : loaded.profiles) p.params[name] = value;
    }
  }
  // DDS: state, events, decisions and poses out; battery (with --battery dds|dds-px4) and, with
  // --dds-commands, commands in.
  std::shared_ptr<runtime::DdsBridge> bridge;
  const bool dds_battery = a.battery == "dds" || a.battery == "dds-px4";
  if (dds_battery && !a.dds.enabled()) {
    throw std::invalid_argument("--battery " + a.battery +
                                " needs DDS: --dds, or --domain N (alias --dds-domain N)");
  }
  if (a.dds_commands && a.dds_no_commands) {
    throw std::invalid_argument("--dds-commands and --dds-no-commands contradict each other");
  }
  if ((a.dds_commands || a.map_frame != "map" || a.camera_frame != "camera") && !a.dds.enabled()) {
    throw std::invalid_argument(
        "--dds-commands / --map-frame / --camera-frame need --dds (or --domain N)");
  }
  if (a.dds.enabled()) {
    runtime::DdsBridgeOptions bo;
    bo.dds = a.dds.resolve();
    bo.accept_commands = a.dds_commands;
    bo.map_frame = a.map_frame;
    bo.camera_frame = a.camera_frame;
    if (a.dds_commands && !bo.dds.security.enabled()) {
      std::fprintf(stderr,
                   "slamadapt: warning: --dds-commands without --dds-security: any participant on "
                   "%s can steer this run (see docs/dds-security.md)\n",
                   a.dds.describe().c_str());
    }
    bo.battery = a.battery == "dds-px4" ? runtime::BatteryInput::kPx4BatteryStatus
                                        : runtime::BatteryInput::kRos2BatteryState;
    for (const auto& p : loaded.profiles) bo.profile_names.push_back(p.name);
    bo.validate();
    bridge = std::make_shared<runtime::DdsBridge>(bo);
  }
  std::unique_ptr<runtime::BatteryReader> battery =
      dds_battery ? std::make_unique<runtime::DdsBatteryReader>(bridge)
                  : runtime::make_battery_reader(a.battery);
  RuntimeOptions opts = options;
  opts.energy_model = energy_model_of(a.battery);

  auto runtime_ptr = std::make_unique<runtime::Runtime>(opts, std::move(pipeline),
                                                        std::move(loaded.profiles), std::move(battery));
  runtime::Runtime& rt = *runtime_ptr;
  std::shared_ptr<runtime::RunRecorder> recorder;
  if (!a.out.empty()) {
    recorder = std::make_shared<runtime::RunRecorder>(runtime::RunOutputPaths::in(a.out));
    rt.add_observer(recorder);
  }
  if (bridge) {
    rt.add_observer(std::make_shared<runtime::DdsObserver>(bridge));
    // Always an inbox: with commands off the bridge still answers each one ("disabled"), and those
    // answers reach events.jsonl through the runtime.
    rt.add_command_inbox(std::make_shared<runtime::DdsCommandInbox>(bridge));
  }
  Progress progress(!a.quiet);
  auto progress_observer = std::make_shared<runtime::CallbackObserver>();
  progress_observer->state = [&progress](const runtime::RuntimeState& s) { progress.update(s); };
  rt.add_observer(progress_observer);

  // DDS peers that come and go: a watcher reports each change of the readers matched by the state
  // and events writers as a dds_peers event (events.jsonl, DDS). It is joined right after the run;
  // once stop() has begun, report_event refuses, so kStopped stays the last event.
  std::mutex peers_mutex;
  std::condition_variable peers_cv;
  bool peers_stop = false;
  std::thread peers_watcher;
  if (bridge) {
    peers_watcher = std::thread([&] {
      std::uint32_t state_readers = 0, event_readers = 0;
      std::unique_lock lock(peers_mutex);
      while (!peers_cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return peers_stop; })) {
        const runtime::DdsWriterStatus st = bridge->state_writer_status();
        const runtime::DdsWriterStatus ev = bridge->events_writer_status();
        if (st.matched == state_readers && ev.matched == event_readers) continue;
        runtime::AdaptationEvent e;
        e.kind = runtime::EventKind::kDdsPeers;
        e.reason = "DDS readers of state " + std::to_string(state_readers) + " -> " +
                   std::to_string(st.matched) + ", of events " + std::to_string(event_readers) +
                   " -> " + std::to_string(ev.matched) + " (state readers matched so far: " +
                   std::to_string(st.matched_total) + ")";
        state_readers = st.matched;
        event_readers = ev.matched;
        (void)rt.report_event(std::move(e));
      }
    });
  }
  const auto stop_peers_watcher = [&] {
    if (!peers_watcher.joinable()) return;
    {
      std::lock_guard lock(peers_mutex);
      peers_stop = true;
    }
    peers_cv.notify_all();
    peers_watcher.join();
  };

  runtime::EnergyMeasurement machine_energy(0.0);  // RAPL, if readable; else the battery model's
  g_interrupted = false;
  handle_stop_signals(true);
  machine_energy.start();
  runtime::RunSummary summary;
  try {
    summary = rt.run_source(*source, &g_interrupted);
  } catch (...) {
    stop_peers_watcher();
    throw;
  }
  stop_peers_watcher();
  const double machine_energy_j = machine_energy.joules();
  const bool rapl = std::string(machine_energy.source()) == runtime::kEnergySourceRapl;
  handle_stop_signals(false);
  progress.done();

  std::string tracking;  ///< the summary's tracking line (with --out)
  runtime::AccuracyResult accuracy;
  accuracy.why_not = "no --out folder (ground truth is evaluated from the written trajectories)";
  std::vector<std::string> write_errors;
  if (recorder) {
    recorder->finish();
    // Trajectories that failed to write are not read back (/dev/full reads as endless zeros).
    if (recorder->write_errors().empty()) {
      accuracy = runtime::evaluate_accuracy(recorder->paths());
    } else {
      accuracy.why_not = "the run's files could not be written";
    }
    nlohmann::json extra = {{"source", a.source},
                            {"pipeline", a.pipeline},
                            {"profiles_file", loaded.from},
                            {"default_profile", default_profile},
                            {"realtime", a.realtime},
                            {"gate", runtime::gate_spec(options)},  // as run, defaults resolved
                            {"switching", !a.no_switching},
                            {"switcher", {{"cost", a.switch_cost.empty() ? "time" : a.switch_cost},
                                          {"down_margin", options.switcher.down_margin},
                                          {"down_dwell_s", options.switcher.down_dwell_s},
                                          {"min_dwell_s", options.switcher.min_dwell_s}}},
                            {"interrupted", g_interrupted.load()},
                            {"source_untaken", source->counters().untaken},
                            {"source_gaps_skipped", source->counters().gaps_skipped},
                            {"rows_written", recorder->rows_written()},
                            {"energy_source", machine_energy.source()}};
    if (rapl) {
      extra["energy_measured_j"] = machine_energy_j;
    } else {
      extra["energy_not_measured"] = machine_energy.why_modelled();
    }
    // Tracking loss and the battery / budget traces, read back from frames.csv (when it was
    // written whole).
    if (recorder->write_errors().empty()) {
      const runtime::RunTraces traces =
          runtime::summarise_rows(runtime::read_frame_rows(recorder->paths().frames_csv));
      extra.update(nlohmann::json::parse(runtime::run_traces_json(traces)));
      tracking = runtime::tracking_line(traces);
    }
    runtime::PlotOptions po;
    po.title = a.source;
    po.events_jsonl = recorder->paths().events_jsonl;
    if (const runtime::Measure m = rt.options().intensity_measure; m != runtime::Measure::kIntensityKl) {
      po.intensity_label = "delta_I: measure '" + std::string(runtime::to_string(m)) +
                           "' against the last kept frame (its own units)";
    }
    write_errors = write_final_outputs(
        *recorder,
        runtime::summary_json_text(summary, accuracy, rt.profiles(), extra.dump()) + "\n",
        a.no_plot ? nullptr : &po);
  }
  if (!a.map_ply.empty()) {
    rt.export_map(a.map_ply);  // the SLAM thread is joined: the map is final
  }
  print_summary(a, summary, accuracy, rt.profiles(), loaded.from, default_profile);
  if (rapl) {
    std::printf("  energy measured (RAPL, every process on the packages): %.1f J over the run\n",
                machine_energy_j);
  } else {
    std::printf("  energy: modelled (the battery model above; no RAPL: %s)\n",
                machine_energy.why_modelled().c_str());
  }
  if (!a.map_ply.empty()) std::printf("  map: %s\n", a.map_ply.c_str());
  if (tracking.empty()) {
    tracking = "tracking: " + std::to_string(summary.counters.tracking_lost) + " of " +
               std::to_string(summary.counters.processed) +
               " processed frames lost (-o DIR says when)";
  }
  std::printf("  %s\n", tracking.c_str());
  runtime::throw_write_errors(write_errors);
  if (summary.stop_reason == runtime::StopReason::kSourceFailed ||
      summary.stop_reason == runtime::StopReason::kSlamFault) {
    throw std::runtime_error("run ended early: " + std::string(to_string(summary.stop_reason)) +
                             ": " + summary.stop_detail + " (outputs and summary were written)");
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Run a frame source through the runtime (divergence, battery-aware gate, profile switching) "
      "into SLAM; with no arguments: the synthetic scene, shipped profiles, simulated battery");
  const RuntimeOptions defaults;
  cmd->add_option("--source", args->source,
                  "Frame source: tum:PATH, icl:PATH, synthetic:PRESET?seed=N, openni2:DEVICE, or "
                  "a plain TUM-layout folder (docs/sources.md)")
      ->default_str(std::string("the demo: ") + std::string(runtime::kDefaultSourceUri) +
                    " with the demo's battery, gate, measure and switcher defaults (each shown "
                    "as 'demo:'; docs/runtime.md)");
  cmd->add_option("--profiles", args->profiles,
                  "Profile file or folder ('none': one profile with the pipeline's defaults)")
      ->default_str("the shipped profiles for the pipeline");
  cmd->add_option("--pipeline", args->pipeline, "SLAM pipeline name");
  cmd->add_option("--battery", args->battery,
                  "sim[:capacity_j=..,initial=..,idle_w=..,processing_w=..] | fixed:LEVEL | "
                  "sysfs[:FOLDER] | script:FILE.csv | dds | dds-px4 (from the DDS battery topic; "
                  "needs --dds)")
      ->default_str(std::string("sim; without --source: ") + kDemoBattery);
  add_number(cmd, "--target-ate", args->target_ate_m, NumberRule::positive(),
             "Application's maximum ATE, metres")
      ->default_str("none");
  add_number(cmd, "--frame-budget-ms", args->frame_budget_ms, NumberRule::positive(),
             "Maximum SLAM time per frame, ms")
      ->default_str("none");
  cmd->add_flag("--realtime", args->realtime,
                "Play recorded data at its recorded rate; frames the runtime cannot take are dropped "
                "(default: as fast as consumed, nothing dropped for lack of room)");
  add_number(cmd, "--speed", args->speed, NumberRule::positive(), "Real-time playback speed factor");
  cmd->add_option("-o,--out,--output", args->out,
                  "Folder for trajectory, frames.csv, events.jsonl, summary.json, plot.png "
                  "(--output: old spelling)")
      ->default_str("none");
  cmd->add_option("--map", args->map_ply,
                  "Write the fused map at the end of the run as a PLY point cloud (the pipeline's "
                  "export_map; kinfu: TSDF surface points with normals and grey)")
      ->default_str("none");
  add_number(cmd, "--max-frames", args->max_frames, NumberRule::integer_from(0),
             "Stop after this many source frames (0 = all)");
  cmd->add_option("--gate", args->gate,
                  "divergence | every | fixed:K[:P] (keep 1 in K from frame P) | "
                  "budget[:M1+M2][@path][@guard] (hold --keep-fraction with motion measures; "
                  "budget alone = budget:align@path; @path: measures frame to frame, added up; "
                  "@guard: SLAM's tracking quality forces keeps)")
      ->default_str(std::string("divergence, or budget with --keep-fraction / --max-slam-fps, or the "
                                "profile file's run: gate; demo: ") +
                    kDemoGate);
  add_number(cmd, "--keep-fraction", args->keep_fraction, NumberRule{0.0, 1.0, true},
             "Budget gate: keep this fraction of the frames (implies --gate budget)")
      ->default_str(format_number(defaults.gate.budget.keep_fraction));
  add_number(cmd, "--max-slam-fps", args->max_slam_fps, NumberRule::positive(),
             "Budget gate: at most this many SLAM frames per second of stream (implies --gate "
             "budget)")
      ->default_str("none");
  cmd->add_option("--tau-i", args->tau_i, "Intensity threshold range MIN[:MAX], nats")
      ->default_str(format_number(defaults.gate.tau_min_intensity) + ":" +
                    format_number(defaults.gate.tau_max_intensity));
  cmd->add_option("--tau-d", args->tau_d, "Depth threshold range MIN[:MAX], nats")
      ->default_str(format_number(defaults.gate.tau_min_depth) + ":" +
                    format_number(defaults.gate.tau_max_depth));
  cmd->add_option("--law", args->law, "Threshold law of the battery: power | linear | constant")
      ->default_str("power");
  add_number(cmd, "--gamma", args->gamma, NumberRule::positive(), "Exponent of the power law")
      ->default_str(format_number(defaults.gate.gamma));
  add_number(cmd, "--kappa", args->kappa, NumberRule{0.0, 1.0, true},
             "Cap: tau <= kappa * active profile's MS bound")
      ->default_str(format_number(defaults.gate.kappa));
  add_number(cmd, "--max-gap", args->max_gap_s, NumberRule::positive(),
             "Keep a frame when this long passed since the last kept one, s")
      ->default_str(format_number(defaults.gate.max_gap_s));
  add_number(cmd, "--backlog-weight", args->backlog_weight, NumberRule::non_negative(),
             "Threshold pressure per unit of SLAM backlog")
      ->default_str(format_number(defaults.gate.backlog_weight));
  cmd->add_flag("--no-switching", args->no_switching, "Keep the initial profile (commands still apply)");
  cmd->add_option("--switch-statistic", args->statistic,
                  "Divergence statistic compared with the profiles' bounds: raw | quantile (of "
                  "the last --switch-window kept frames); must be the profile file's")
      ->default_str("quantile");
  add_number(cmd, "--switch-window", args->switch_window, NumberRule::integer_in(1, 64),
             "Kept frames the quantile statistic looks at")
      ->default_str(std::to_string(defaults.switcher.window_frames));
  add_number(cmd, "--switch-quantile", args->switch_quantile, NumberRule{0.0, 1.0, true},
             "Quantile of the statistic (nearest rank), in (0, 1]")
      ->default_str(format_number(defaults.switcher.quantile));
  cmd->add_option("--switch-cost", args->switch_cost,
                  "What makes a profile cheaper: time (time_per_frame_ms, per processed frame) | "
                  "energy (energy_j_per_frame, per input frame: counts a profile's keep_fraction)")
      ->default_str("time, or the profile file's run: switch_cost");
  cmd->add_option("--switch-stride", args->switch_stride,
                  "What a kept frame's divergence is taken against: kept (the previous kept "
                  "frame) | consecutive (the previous input frame)")
      ->default_str("kept");
  add_number(cmd, "--min-dwell", args->min_dwell_s, NumberRule::non_negative(),
             "Minimum time between switches, s")
      ->default_str(format_number(defaults.switcher.min_dwell_s));
  add_number(cmd, "--down-dwell", args->down_dwell_s, NumberRule::non_negative(),
             "Calm time before switching down, s")
      ->default_str(format_number(defaults.switcher.down_dwell_s) +
                    "; demo: " + format_number(kDemoDownDwellS) + "; or the profile file's run:");
  add_number(cmd, "--down-margin", args->down_margin, NumberRule{0.0, 1.0, true},
             "Calm means s <= margin * cheaper bound")
      ->default_str(format_number(defaults.switcher.down_margin) +
                    "; demo: " + format_number(kDemoDownMargin) + "; or the profile file's run:");
  cmd->add_option("--initial-profile", args->initial_profile, "Profile to start with")
      ->default_str("the cheapest eligible");
  cmd->add_option("--intensity-measure", args->intensity_measure,
                  "Intensity measure of the divergence gate and the switcher: intensity_kl, exposure, emd, windowed; or a motion measure (photometric, geometric, flow, align) for fixed thresholds in its own units")
      ->default_str(std::string("intensity_kl; demo: ") + kDemoMeasure);
  add_number(cmd, "--watchdog", args->watchdog_s, NumberRule::positive(), "SLAM stall timeout, s")
      ->default_str(format_number(defaults.slam_watchdog_timeout_s));
  cmd->add_option("--on-fault", args->on_fault, "restart | stop");
  add_number(cmd, "--input-queue", args->input_queue, NumberRule::integer_from(1),
             "Input queue capacity, frames")
      ->default_str(std::to_string(defaults.input_queue_capacity));
  add_number(cmd, "--slam-queue", args->slam_queue, NumberRule::integer_from(1),
             "SLAM queue capacity, frames")
      ->default_str(std::to_string(defaults.slam_queue_capacity));
  add_number(cmd, "--max-stamp-step", args->max_stamp_step_s, NumberRule::positive(),
             "A stamp step longer than this is a jump, s: reported in events, not waited for "
             "under --realtime, not charged to the battery")
      ->default_str(format_number(defaults.max_stamp_step_s));
  cmd->add_option("--set", args->set, "Pipeline parameter for every profile, NAME=VALUE (repeatable)");
  cmd->add_flag("--quiet", args->quiet, "No progress line");
  add_dds_options(cmd, args->dds, true, "runtime");
  cmd->add_flag("--dds-commands", args->dds_commands,
                "Take commands from DDS (pause, force a profile, targets); warns without "
                "--dds-security (default: every DDS command is answered 'disabled')");
  cmd->add_flag("--dds-no-commands", args->dds_no_commands,
                "Old spelling of the default: refuse every DDS command");
  cmd->add_option("--map-frame", args->map_frame, "DDS pose/odom/tf: the world's frame id")
      ->capture_default_str();
  cmd->add_option("--camera-frame", args->camera_frame, "DDS odom/tf: the camera's frame id")
      ->capture_default_str();
  cmd->add_flag("--no-plot", args->no_plot, "Do not draw plot.png");
  cmd->callback([args] { run(*args); });
}

}  // namespace slamadapt::cli
