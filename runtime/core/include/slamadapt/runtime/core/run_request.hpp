// What a run is asked to do, and the one rule that turns the request and a profile file into the
// RuntimeOptions a Runtime runs with. `slamadapt run` maps its flags onto a RunRequest and calls
// resolve_run; so does any program that embeds the runtime (README, "Use it as a library").
//
//   runtime::RunRequest request;               // unset fields: the profile file's, else defaults
//   request.keep_fraction = 0.5;
//   auto loaded = profiles::load_profiles(file, {p->name(), p->describe_params()}, source_uri);
//   runtime::ResolvedRun run = runtime::resolve_run(request, loaded, source->info().nominal_rate_hz);
//   runtime::Runtime rt(run.options, std::move(p), loaded.profiles, make_battery_reader(request.battery));
//
// The rule: the file fills what the request leaves unset — its run: gate (only when no gate option
// is set: gate, keep_fraction, max_slam_fps, tau_intensity, tau_depth), switch cost, down margin,
// down dwell, and its divergence definition (intensity measure, stride, statistic, window,
// quantile). A request whose measure, stride or statistic differs from the file's is refused
// (std::invalid_argument naming both: the bounds would mean nothing); anything else it sets (a
// budget, a battery, targets) is taken. ResolvedRun::from_file lists what the file decided.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "slamadapt/policies/divergence_statistic.hpp"
#include "slamadapt/policies/frame_gate.hpp"
#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"

namespace slamadapt::runtime {

/// A threshold range [min, max] in nats (the divergence gate's tau range).
struct ThresholdRange {
  double min = 0.0;
  double max = 0.0;
};

/// Every choice a run takes from its user. Unset optionals take the profile file's value (the
/// fields the rule above names), else RuntimeOptions' default. Values are checked by resolve_run
/// (RuntimeOptions::validate), not here.
struct RunRequest {
  // The gate.
  std::optional<std::string> gate;  ///< a gate spec (gate_spec.hpp); unset: file's, else divergence
  std::optional<double> keep_fraction;  ///< budget gate's fraction in [0, 1]; implies budget
  std::optional<double> max_slam_fps;   ///< budget gate: SLAM frames per stream second; implies budget
  std::optional<ThresholdRange> tau_intensity, tau_depth;  ///< divergence gate thresholds, nats
  std::optional<policies::ThresholdLaw> law;
  std::optional<double> gamma, kappa, max_gap_s, backlog_weight;
  // The switcher.
  bool switching = true;
  std::optional<policies::DivergenceStatistic> statistic;
  std::optional<int> switch_window;
  std::optional<double> switch_quantile;
  std::optional<policies::DivergenceStride> switch_stride;
  std::optional<policies::CostMetric> switch_cost;
  std::optional<double> min_dwell_s, down_dwell_s, down_margin;
  std::string initial_profile;  ///< empty: the switcher's choice
  std::optional<Measure> intensity_measure;  ///< delta_I of the gate and the switcher (not depth_kl)
  std::optional<double> target_ate_m, frame_budget_ms;
  // The run.
  bool realtime = false;  ///< live queues (drop oldest) instead of offline (wait for room)
  /// Battery spec (sources/battery_reader.hpp, make_battery_reader); a sim spec is also the energy
  /// model charged per processed frame. "dds" / "dds-px4" read the DDS bridge's battery topic.
  std::string battery = "sim";
  std::optional<double> watchdog_s, max_stamp_step_s;
  std::optional<FaultPolicy> on_fault;
  std::optional<std::size_t> input_queue, slam_queue;
  /// A profile file made for another camera (or that does not say) is refused, not warned about.
  bool profiles_strict = false;
  /// Where the runtime's threads run (RuntimeOptions::cpu_affinity); empty: unpinned.
  CpuAffinity cpu_affinity;

  /// True when any gate option is set (then the file's run: gate is not taken).
  [[nodiscard]] bool gate_given() const;
};

/// What resolve_run made of a request.
struct ResolvedRun {
  RuntimeOptions options;                 ///< validated
  std::vector<std::string> from_file;     ///< "run.gate budget:photometric", one per value taken
  /// What the caller should say (console) before running; also in options.start_notes, which the
  /// runtime posts as profiles_warning events: e.g. the file was made for another camera.
  std::vector<std::string> warnings;
};

/// The request alone (no profile file): RuntimeOptions from the request and the defaults.
/// `stream_fps` turns max_slam_fps into a keep fraction. Throws std::invalid_argument naming each
/// bad value.
[[nodiscard]] ResolvedRun resolve_run(const RunRequest& request, double stream_fps = 30.0);

/// The request with a loaded profile file, by the rule at the top of this file. A bad gate in the
/// file's run: section is refused naming the file.
[[nodiscard]] ResolvedRun resolve_run(const RunRequest& request,
                                      const profiles::LoadedProfiles& file,
                                      double stream_fps = 30.0);

/// "" when some profile meets `targets` by its own measured metrics (ate_m <= max_ate_m and
/// time_per_frame_ms <= frame_budget_ms; the switcher's eligibility rule) or no target is set;
/// else one line saying which target nothing meets and the nearest profile.
[[nodiscard]] std::string unmet_targets(const std::vector<profiles::Profile>& profiles,
                                        const policies::ApplicationTargets& targets);

/// resolve_run with the stream's rate and camera from `source`: a file made for another camera
/// (profiles::camera_mismatch) is a warning, or refused with request.profiles_strict. A source that
/// does not know its image size yet (width 0: a DDS camera before its first image) is not checked.
[[nodiscard]] ResolvedRun resolve_run(const RunRequest& request,
                                      const profiles::LoadedProfiles& file,
                                      const SourceInfo& source);

/// The camera of `source` as a profile file records it.
[[nodiscard]] profiles::CameraInfo camera_of(const SourceInfo& source);

/// True for "dds" and "dds-px4": the battery comes from the DDS bridge (dds/dds_runtime.hpp).
[[nodiscard]] bool battery_from_dds(const std::string& battery_spec);

}  // namespace slamadapt::runtime
