#include "slamadapt/runtime/report/run_report.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/base/output_file.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/report/run_traces.hpp"
#include "slamadapt/runtime/sources/energy_meter.hpp"
#include "slamadapt/base/parse_number.hpp"
#include "slamadapt/base/threads.hpp"
#include "slamadapt/slam/metrics.hpp"

namespace slamadapt::runtime {
namespace {

/// Throttled progress line on stderr, only when stderr is a terminal.
class ProgressLine final : public RuntimeObserver {
 public:
  void on_state(const RuntimeState& s) override {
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
  void done() const {
    if (dirty_) std::fprintf(stderr, "\n");
  }

 private:
  std::chrono::steady_clock::time_point last_{};
  bool dirty_ = false;
};

/// profiles_warning events posted during the run (they have a stream time; the start notes have
/// none and were printed by whoever resolved the run), as a console line each.
class WarningLines final : public RuntimeObserver {
 public:
  void on_event(const AdaptationEvent& e) override {
    if (e.kind != EventKind::kProfilesWarning || !std::isfinite(e.t_s)) return;
    // A new line first when the progress line may be on the terminal.
    std::fprintf(stderr, "%sslamadapt run: warning: %s\n", isatty(STDERR_FILENO) == 1 ? "\n" : "",
                 e.reason.c_str());
  }
};

unsigned long long u(std::uint64_t v) { return static_cast<unsigned long long>(v); }

void print_counts(FILE* f, const RunReportOptions& options, const RunSummary& s,
                  const std::vector<profiles::Profile>& profs) {
  const auto& c = s.counters;
  auto pct = [&](std::uint64_t n) { return c.frames_in ? 100.0 * double(n) / double(c.frames_in) : 0.0; };
  std::fprintf(f, "slamadapt run: %s — %s%s\n", options.source.c_str(),
               std::string(to_string(s.stop_reason)).c_str(),
               s.stop_detail.empty() ? "" : (" (" + s.stop_detail + ")").c_str());
  std::fprintf(f, "  frames: %llu in, %llu kept (%.1f%%), %llu processed; dropped: %llu below "
               "threshold, %llu input queue full, %llu SLAM queue full, %llu invalid, %llu fixed rate\n",
               u(c.frames_in), u(c.kept_by_gate), pct(c.kept_by_gate), u(c.processed),
               u(c.dropped_below_threshold), u(c.dropped_input_queue_full),
               u(c.dropped_slam_queue_full), u(c.dropped_invalid), u(c.dropped_fixed_rate));
  std::fprintf(f, "  profiles (%s)%s:", options.profiles_from.c_str(),
               options.default_profile
                   ? " — single profile 'default' = the pipeline's default parameters"
                   : "");
  for (std::size_t i = 0; i < profs.size(); ++i) {
    std::fprintf(f, " %s %llu", profs[i].name.c_str(),
                 u(i < s.frames_per_profile.size() ? s.frames_per_profile[i] : 0));
  }
  std::fprintf(f, " frames; %llu switches; final %s\n", u(c.profile_switches),
               s.final_profile.c_str());
  std::fprintf(f, "  time: %.2f s stream, %.2f s wall; SLAM %.1f ms/frame (p99 %.1f, total %.2f s); "
               "runtime gate work p50 %.3f ms, p99 %.3f ms\n",
               s.stream_duration_s, s.wall_duration_s, s.slam_ms.mean_ms, s.slam_ms.p99_ms,
               s.slam_ms.total_ms * 1e-3, s.gate_work_ms.p50_ms, s.gate_work_ms.p99_ms);
  const double used = std::isfinite(s.energy_used_j) ? s.energy_used_j : s.frame_energy_j;
  std::fprintf(f, "  battery %s: %.1f J used (%.2f W over the stream), state of charge %.3f\n",
               s.battery.c_str(), used, s.stream_duration_s > 0 ? used / s.stream_duration_s : 0.0,
               s.final_state_of_charge);
}

// The application's targets against the profiles and against what the run measured: the
// summary.json "targets" member and the printed line ("" without targets).
nlohmann::json check_targets(const RuntimeOptions& o, const std::vector<profiles::Profile>& profs,
                             const AccuracyResult& acc, const RunSummary& s, std::string& line) {
  const policies::ApplicationTargets& t = o.targets;
  const bool ate = std::isfinite(t.max_ate_m), time = std::isfinite(t.frame_budget_ms);
  if (!ate && !time) return nullptr;
  const std::string unmet = unmet_targets(profs, t);
  std::vector<std::string> missed;
  if (!unmet.empty()) missed.push_back(unmet);
  if (ate && acc.available && acc.ate_rmse_m > t.max_ate_m) {
    missed.push_back("the run's ATE " + format_number(acc.ate_rmse_m) + " m exceeds the target " +
                     format_number(t.max_ate_m) + " m");
  }
  if (time && s.slam_ms.count > 0 && s.slam_ms.mean_ms > t.frame_budget_ms) {
    missed.push_back("the run's SLAM time " + format_number(s.slam_ms.mean_ms) +
                     " ms/frame exceeds the budget " + format_number(t.frame_budget_ms) + " ms");
  }
  nlohmann::json j = {{"max_ate_m", ate ? nlohmann::json(t.max_ate_m) : nlohmann::json(nullptr)},
                      {"frame_budget_ms",
                       time ? nlohmann::json(t.frame_budget_ms) : nlohmann::json(nullptr)},
                      {"profiles_meet", unmet.empty()},
                      {"measured_ate_m",
                       acc.available ? nlohmann::json(acc.ate_rmse_m) : nlohmann::json(nullptr)},
                      {"met", missed.empty()},
                      {"missed", missed}};
  line = missed.empty() ? "targets: met" : "targets: MISSED: ";
  for (std::size_t i = 0; i < missed.size(); ++i) line += (i ? "; " : "") + missed[i];
  if (missed.empty() && ate && !acc.available) line += " by the profiles (no ground truth to check the run)";
  return j;
}

}  // namespace

struct RunReport::Impl {
  Runtime& runtime;
  RunReportOptions options;
  std::shared_ptr<RunRecorder> recorder;
  std::shared_ptr<ProgressLine> progress;
  EnergyMeasurement machine_energy{0.0};  // RAPL, if readable; else the battery model's

  Impl(Runtime& rt, RunReportOptions o) : runtime(rt), options(std::move(o)) {}

  nlohmann::json summary_extra(const RunSummary& summary, const FrameSource* source,
                               bool interrupted, double energy_j, bool rapl) const {
    const RuntimeOptions& o = runtime.options();
    nlohmann::json extra = {{"source", options.source},
                            {"pipeline", options.pipeline},
                            {"profiles_file", options.profiles_from},
                            {"profiles_file_decided", options.from_file},
                            {"default_profile", options.default_profile},
                            {"realtime", !o.block_when_full},
                            {"gate", gate_spec(o)},  // as run, defaults resolved
                            // what the profiles' bounds were compared in
                            {"divergence", run_divergence(o).describe()},
                            {"switching", o.switching},
                            {"switcher", {{"cost", policies::to_string(o.switcher.cost)},
                                          {"down_margin", o.switcher.down_margin},
                                          {"down_dwell_s", o.switcher.down_dwell_s},
                                          {"min_dwell_s", o.switcher.min_dwell_s}}},
                            {"interrupted", interrupted},
                            {"rows_written", recorder->rows_written()},
                            {"energy_source", machine_energy.source()},
                            {"cpu_affinity", o.cpu_affinity.empty()
                                                 ? nlohmann::json(nullptr)
                                                 : nlohmann::json(to_string(o.cpu_affinity))},
                            {"memory", {{"peak_rss_mb", double(slam::peak_memory_bytes()) / (1024.0 * 1024.0)}}}};
    if (source != nullptr) {
      // What the frames had; a source that knows its camera only from its frames (dds:) and
      // sent none has no camera to say.
      const profiles::CameraInfo camera = summary.camera.empty() ? camera_of(source->info())
                                                                 : summary.camera;
      extra["camera"] = camera.empty() ? nlohmann::json(nullptr) : nlohmann::json(camera.describe());
      extra["source_untaken"] = source->counters().untaken;
      extra["source_gaps_skipped"] = source->counters().gaps_skipped;
    }
    if (rapl) {
      extra["energy_measured_j"] = energy_j;
    } else {
      extra["energy_not_measured"] = machine_energy.why_modelled();
    }
    return extra;
  }

  // Closes the files and writes summary.json and plot.png; returns what it found.
  RunOutcome write_files(const RunSummary& summary, const FrameSource* source, bool interrupted,
                         double energy_j, bool rapl) {
    RunOutcome out;
    recorder->finish();
    out.write_errors = recorder->write_errors();
    // Trajectories that failed to write are not read back (/dev/full reads as endless zeros).
    if (out.write_errors.empty()) {
      out.accuracy = evaluate_accuracy(recorder->paths());
    } else {
      out.accuracy.why_not = "the run's files could not be written";
    }
    nlohmann::json extra = summary_extra(summary, source, interrupted, energy_j, rapl);
    if (nlohmann::json t = check_targets(runtime.options(), runtime.profiles(), out.accuracy,
                                         summary, out.targets_line);
        !t.is_null()) {
      extra["targets"] = std::move(t);
    }
    // Tracking loss and the battery / budget traces, read back from frames.csv (when whole).
    if (out.write_errors.empty()) {
      const RunTraces traces = summarise_rows(read_frame_rows(recorder->paths().frames_csv));
      extra.update(nlohmann::json::parse(run_traces_json(traces)));
      out.tracking_line = tracking_line(traces);
    }
    try {
      write_file_atomically(
          recorder->paths().summary_json,
          summary_json_text(summary,
                            out.accuracy,
                            runtime.profiles(),
                            extra.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)) +
              "\n");
    } catch (const std::exception& e) {
      out.write_errors.emplace_back(e.what());
    }
    if (options.plot) {
      PlotOptions po;
      po.title = options.source;
      po.events_jsonl = recorder->paths().events_jsonl;
      if (const Measure m = runtime.options().intensity_measure; m != Measure::kIntensityKl) {
        po.intensity_label = "delta_I: measure '" + std::string(to_string(m)) +
                             "' against the last kept frame (its own units)";
      }
      try {
        write_divergence_plot(recorder->paths().frames_csv, recorder->paths().plot_png, po);
      } catch (const std::exception& e) {
        out.write_errors.emplace_back(e.what());
      }
    }
    return out;
  }

  void print(const RunSummary& s, const RunOutcome& out, double energy_j, bool rapl) const {
    FILE* f = options.print_to;
    if (f == nullptr) return;
    print_counts(f, options, s, runtime.profiles());
    const AccuracyResult& acc = out.accuracy;
    if (acc.available) {
      std::fprintf(f, "  accuracy: ATE %.4f m RMSE over %zu poses", acc.ate_rmse_m, acc.ate_pairs);
      if (acc.rpe_pairs) {
        std::fprintf(f, ", RPE %.4f m / %.3f deg RMSE", acc.rpe_rmse_m, acc.rpe_rot_rmse_deg);
      }
      std::fprintf(f, "\n");
    } else if (recorder) {
      std::fprintf(f, "  accuracy: not available (%s)\n", acc.why_not.c_str());
    }
    if (s.counters.slam_failures) {
      std::fprintf(f, "  SLAM faults: %llu (%llu pipeline restarts)\n", u(s.counters.slam_failures),
                   u(s.pipeline_restarts));
    }
    if (recorder) {
      std::fprintf(f, "  outputs: %s/{trajectory.txt,groundtruth.txt,frames.csv,events.jsonl,"
                   "summary.json%s}\n", options.out_dir.c_str(), options.plot ? ",plot.png" : "");
    } else {
      std::fprintf(f, "  (use --out DIR for the trajectory, per-frame CSV, events, summary and plot)\n");
    }
    if (rapl) {
      std::fprintf(f, "  energy measured (RAPL, every process on the packages): %.1f J over the run\n",
                   energy_j);
    } else {
      std::fprintf(f, "  energy: modelled (the battery model above; no RAPL: %s)\n",
                   machine_energy.why_modelled().c_str());
    }
    if (!options.map_ply.empty()) std::fprintf(f, "  map: %s\n", options.map_ply.c_str());
    if (!out.targets_line.empty()) std::fprintf(f, "  %s\n", out.targets_line.c_str());
    const std::string tracking =
        !out.tracking_line.empty()
            ? out.tracking_line
            : "tracking: " + std::to_string(s.counters.tracking_lost) + " of " +
                  std::to_string(s.counters.processed) + " processed frames lost (-o DIR says when)";
    std::fprintf(f, "  %s\n", tracking.c_str());
  }
};

RunReport::RunReport(Runtime& runtime, RunReportOptions options)
    : impl_(std::make_unique<Impl>(runtime, std::move(options))) {
  if (!impl_->options.out_dir.empty()) {
    impl_->recorder = std::make_shared<RunRecorder>(RunOutputPaths::in(impl_->options.out_dir));
    runtime.add_observer(impl_->recorder);
  }
  runtime.add_observer(std::make_shared<WarningLines>());
  if (impl_->options.progress && isatty(STDERR_FILENO) == 1) {
    impl_->progress = std::make_shared<ProgressLine>();
    runtime.add_observer(impl_->progress);
  }
  impl_->machine_energy.start();
}

RunReport::~RunReport() = default;

const RunRecorder* RunReport::recorder() const { return impl_->recorder.get(); }

RunOutcome RunReport::finish(const RunSummary& summary, const FrameSource* source,
                             bool interrupted) {
  Impl& m = *impl_;
  const double energy_j = m.machine_energy.joules();
  const bool rapl = std::string(m.machine_energy.source()) == kEnergySourceRapl;
  if (m.progress) m.progress->done();
  RunOutcome out;
  out.accuracy.why_not = "no --out folder (ground truth is evaluated from the written trajectories)";
  if (m.recorder) {
    out = m.write_files(summary, source, interrupted, energy_j, rapl);
  } else {
    (void)check_targets(m.runtime.options(), m.runtime.profiles(), out.accuracy, summary,
                        out.targets_line);
  }
  if (!m.options.map_ply.empty()) {
    try {
      m.runtime.export_map(m.options.map_ply);  // the SLAM thread is joined: the map is final
    } catch (const std::runtime_error& e) {
      out.write_errors.emplace_back(e.what());
    }
  }
  m.print(summary, out, energy_j, rapl);
  throw_write_errors(out.write_errors);
  return out;
}

}  // namespace slamadapt::runtime
