#include "slamadapt/runtime/core/run_request.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/base/parse_number.hpp"

namespace slamadapt::runtime {
namespace {

bool is_sim_battery(const std::string& spec) { return spec == "sim" || spec.rfind("sim:", 0) == 0; }

// The gate: its spec (budget when only a budget is given), the budget, the thresholds.
void apply_gate(const RunRequest& r, const std::string& spec, double stream_fps,
                RuntimeOptions& o) {
  const bool budget_given = r.keep_fraction || r.max_slam_fps;
  try {
    apply_gate_spec(spec, o);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("gate: ") + e.what());
  }
  if (budget_given && o.gate.mode != policies::GateMode::kBudget) {
    throw std::invalid_argument("a keep fraction or a SLAM frame rate needs the budget gate "
                                "(budget[:MEASURES]), not '" + spec + "'");
  }
  if (r.keep_fraction && r.max_slam_fps) {
    throw std::invalid_argument("give a keep fraction or a SLAM frame rate, not both");
  }
  if (r.keep_fraction) o.gate.budget.keep_fraction = *r.keep_fraction;
  if (r.max_slam_fps) {
    o.gate.budget.keep_fraction = policies::keep_fraction_for_rate(*r.max_slam_fps, stream_fps);
  }
  // A budget the user states wins over the profiles' own keep fractions.
  if (budget_given) o.profile_keep_fractions = false;
  if (r.tau_intensity) {
    o.gate.tau_min_intensity = r.tau_intensity->min;
    o.gate.tau_max_intensity = r.tau_intensity->max;
  }
  if (r.tau_depth) {
    o.gate.tau_min_depth = r.tau_depth->min;
    o.gate.tau_max_depth = r.tau_depth->max;
  }
  if (r.law) o.gate.law = *r.law;
  if (r.gamma) o.gate.gamma = *r.gamma;
  if (r.kappa) o.gate.kappa = *r.kappa;
  if (r.max_gap_s) o.gate.max_gap_s = *r.max_gap_s;
  if (r.backlog_weight) o.gate.backlog_weight = *r.backlog_weight;
}

void apply_switcher(const RunRequest& r, RuntimeOptions& o) {
  o.switching = r.switching;
  if (r.statistic) o.switcher.statistic = *r.statistic;
  if (r.switch_window) o.switcher.window_frames = *r.switch_window;
  if (r.switch_quantile) o.switcher.quantile = *r.switch_quantile;
  if (r.switch_cost) o.switcher.cost = *r.switch_cost;
  if (r.switch_stride) o.switcher_stride = *r.switch_stride;
  if (r.min_dwell_s) o.switcher.min_dwell_s = *r.min_dwell_s;
  if (r.down_dwell_s) o.switcher.down_dwell_s = *r.down_dwell_s;
  if (r.down_margin) o.switcher.down_margin = *r.down_margin;
  if (r.target_ate_m) o.targets.max_ate_m = *r.target_ate_m;
  if (r.frame_budget_ms) o.targets.frame_budget_ms = *r.frame_budget_ms;
  o.initial_profile = r.initial_profile;
  if (r.intensity_measure) {
    if (*r.intensity_measure == Measure::kDepthKl) {
      throw std::invalid_argument("intensity measure 'depth_kl' is the depth measure; expected "
                                  "intensity_kl, emd, windowed, exposure, photometric, geometric, "
                                  "flow or align");
    }
    o.intensity_measure = *r.intensity_measure;
    o.divergence.measures.add(*r.intensity_measure);
  }
}

void apply_run(const RunRequest& r, RuntimeOptions& o) {
  o.block_when_full = !r.realtime;
  if (r.watchdog_s) o.slam_watchdog_timeout_s = *r.watchdog_s;
  if (r.max_stamp_step_s) o.max_stamp_step_s = *r.max_stamp_step_s;
  if (r.on_fault) o.on_slam_fault = *r.on_fault;
  if (r.input_queue) o.input_queue_capacity = *r.input_queue;
  if (r.slam_queue) o.slam_queue_capacity = *r.slam_queue;
  o.cpu_affinity = r.cpu_affinity;
  if (is_sim_battery(r.battery)) o.energy_model = parse_simulated_battery(r.battery);
}

ResolvedRun resolve(const RunRequest& r, const std::string& gate, double stream_fps) {
  ResolvedRun out;
  apply_gate(r, gate, stream_fps, out.options);
  apply_switcher(r, out.options);
  apply_run(r, out.options);
  out.options.validate();
  return out;
}

std::string default_gate(const RunRequest& r) {
  return r.keep_fraction || r.max_slam_fps ? "budget" : "divergence";
}

}  // namespace

bool RunRequest::gate_given() const {
  return gate || keep_fraction || max_slam_fps || tau_intensity || tau_depth;
}

std::string unmet_targets(const std::vector<profiles::Profile>& profiles,
                          const policies::ApplicationTargets& targets) {
  const bool ate = std::isfinite(targets.max_ate_m), time = std::isfinite(targets.frame_budget_ms);
  if ((!ate && !time) || profiles.empty()) return {};
  const profiles::Profile* best = nullptr;
  for (const profiles::Profile& p : profiles) {
    const policies::ProfileMetrics& m = p.metrics;
    if (policies::meets_targets(m, targets)) return {};
    if (best == nullptr || (ate ? m.ate_m < best->metrics.ate_m
                                : m.time_per_frame_ms < best->metrics.time_per_frame_ms)) {
      best = &p;
    }
  }
  std::string line = "no profile meets the targets (";
  if (ate) line += "ATE <= " + format_number(targets.max_ate_m) + " m";
  if (ate && time) line += ", ";
  if (time) line += "SLAM time <= " + format_number(targets.frame_budget_ms) + " ms/frame";
  line += "); nearest: " + best->name + " (ATE " + format_number(best->metrics.ate_m) + " m, " +
          format_number(best->metrics.time_per_frame_ms) + " ms/frame); all are treated as eligible";
  return line;
}

profiles::CameraInfo camera_of(const SourceInfo& source) {
  return {source.width, source.height, source.intrinsics.fx, source.intrinsics.fy,
          source.intrinsics.cx, source.intrinsics.cy};
}

ResolvedRun resolve_run(const RunRequest& request, const profiles::LoadedProfiles& file,
                        const SourceInfo& source) {
  ResolvedRun out = resolve_run(request, file,
                                source.nominal_rate_hz > 0.0 ? source.nominal_rate_hz : 30.0);
  if (file.profiles.empty()) return out;
  if (!file.difficulty.empty()) {
    out.options.difficulty_check = {
        true, {file.difficulty.intensity.max, file.difficulty.depth.max}, file.from};
  }
  if (source.width == 0) {  // the camera is known at the first frame: the runtime checks it then
    out.options.camera_check = {true, file.camera, file.from, request.profiles_strict};
    return out;
  }
  if (std::string m = profiles::camera_mismatch(file.camera, camera_of(source), file.from);
      !m.empty()) {
    if (request.profiles_strict) {
      throw std::invalid_argument(m + " (refused: profiles strict; give a file made for this "
                                      "camera, or run without profiles)");
    }
    out.warnings.push_back(m + ": its bounds and metrics may not hold here");
  }
  out.options.start_notes = out.warnings;
  return out;
}

bool battery_from_dds(const std::string& battery_spec) {
  return battery_spec == "dds" || battery_spec == "dds-px4";
}

ResolvedRun resolve_run(const RunRequest& request, double stream_fps) {
  return resolve(request, request.gate.value_or(default_gate(request)), stream_fps);
}

ResolvedRun resolve_run(const RunRequest& request, const profiles::LoadedProfiles& file,
                        double stream_fps) {
  RunRequest r = request;
  std::vector<std::string> taken;
  const profiles::RunSettings& run = file.run;
  const bool take_gate = !r.gate_given() && !run.gate.empty();
  if (take_gate) {
    r.gate = run.gate;
    taken.push_back("run.gate " + run.gate);
  }
  if (!r.switch_cost && !run.switch_cost.empty()) {
    r.switch_cost = policies::parse_cost_metric(run.switch_cost);  // the parser checked it
    taken.push_back("run.switch_cost " + run.switch_cost);
  }
  if (!r.down_margin && run.down_margin) {
    r.down_margin = run.down_margin;
    taken.push_back("run.down_margin " + format_number(*run.down_margin));
  }
  if (!r.down_dwell_s && run.down_dwell_s) {
    r.down_dwell_s = run.down_dwell_s;
    taken.push_back("run.down_dwell_s " + format_number(*run.down_dwell_s));
  }
  // The bounds mean something only in the measure, stride and statistic they were measured in.
  const profiles::DivergenceInfo& d = file.divergence;
  if (!r.intensity_measure) {
    if (const auto m = parse_measure(d.intensity); m && *m != Measure::kDepthKl) {
      r.intensity_measure = *m;
      taken.push_back("divergence.intensity " + d.intensity);
    }
  }
  if (const auto spec = d.statistic_spec()) {
    if (!r.statistic) r.statistic = spec->statistic;
    if (!r.switch_window) r.switch_window = spec->window_frames;
    if (!r.switch_quantile) r.switch_quantile = spec->quantile;
    if (!r.switch_stride) r.switch_stride = policies::parse_divergence_stride(d.stride);
    taken.push_back("divergence.statistic " + d.statistic + " (stride " + d.stride + ")");
  }
  ResolvedRun out;
  try {
    out = resolve(r, r.gate.value_or(default_gate(r)), stream_fps);
  } catch (const std::invalid_argument& e) {
    if (!take_gate) throw;
    throw std::invalid_argument(file.from + ": run.gate '" + run.gate + "': " + e.what());
  }
  if (const std::string mismatch =
          profiles::divergence_mismatch(d, run_divergence(out.options), file.from);
      !mismatch.empty()) {
    throw std::invalid_argument(mismatch +
                                " (match the intensity measure, switch stride and statistic to "
                                "the file's, or run without profiles)");
  }
  out.from_file = std::move(taken);
  return out;
}

}  // namespace slamadapt::runtime
