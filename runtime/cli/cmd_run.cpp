// `slamadapt run`: the product. A frame source goes through the runtime (divergence, battery-aware
// frame gate, profile switching) into a SLAM pipeline; a short summary is printed and, with --out,
// the run's files are written (docs/runtime.md). The flags map onto a runtime::RunRequest
// (run_options.cpp); what follows is the library path of README "Use it as a library": load the
// profiles, resolve_run, a Runtime, DdsAttachment, RunReport.
//
//   slamadapt run                                     the demo (run_demo.hpp): alternating scene
//   slamadapt run --source tum:/data/fr1_rpy --realtime --out run1
//   slamadapt run --gate fixed:3 --no-switching ...   the comparison modes of results-fr1_rpy.md
//
// SIGINT (Ctrl-C), SIGTERM and SIGHUP end the run cleanly: the source stops, queued frames are
// drained, every output is written, and the exit code is as for a run that ended by itself. A
// second signal kills the program. A file that cannot be written is named and the exit code is 1.
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "run_args.hpp"
#include "run_demo.hpp"
#include "slamadapt/base/path_guard.hpp"
#include "slamadapt/base/threads.hpp"
#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/dds/dds_runtime.hpp"
#include "slamadapt/runtime/report/run_report.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/params.hpp"
#include "stop_signals.hpp"

namespace slamadapt::cli {
namespace {

/// --set NAME=VALUE for every profile (a profile "default" with no bound when there is none).
void apply_set(const std::vector<std::string>& set,
               const std::vector<slam::ParamDescription>& desc,
               std::vector<profiles::Profile>& profs) {
  if (set.empty()) return;
  if (profs.empty()) {
    profiles::Profile p;
    p.name = "default";
    p.ms_bound = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    profs.push_back(p);
  }
  for (const auto& assignment : set) {
    const auto [name, value] = slam::parse_param_assignment(desc, assignment);
    for (auto& p : profs) p.params[name] = value;
  }
}

/// The DDS bridge of --dds (nullptr without it), after checking the DDS flags go together.
std::shared_ptr<runtime::DdsBridge> make_bridge(const RunArgs& a,
                                                const std::vector<profiles::Profile>& profs) {
  const bool dds_battery = runtime::battery_from_dds(a.request.battery);
  if (dds_battery && !a.dds.enabled()) {
    throw std::invalid_argument("--battery " + a.request.battery +
                                " needs DDS: --dds, or --domain N (alias --dds-domain N)");
  }
  if (a.dds_commands && a.dds_no_commands) {
    throw std::invalid_argument("--dds-commands and --dds-no-commands contradict each other");
  }
  if ((a.dds_commands || a.map_frame != "map" || a.camera_frame != "camera") && !a.dds.enabled()) {
    throw std::invalid_argument(
        "--dds-commands / --map-frame / --camera-frame need --dds (or --domain N)");
  }
  if (!a.dds.enabled()) return nullptr;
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
  bo.battery = a.request.battery == "dds-px4" ? runtime::BatteryInput::kPx4BatteryStatus
                                              : runtime::BatteryInput::kRos2BatteryState;
  for (const auto& p : profs) bo.profile_names.push_back(p.name);
  bo.validate();
  return std::make_shared<runtime::DdsBridge>(bo);
}

/// Before anything is written: no output over or into an input (the source's files, the profile
/// file), and the map's folder exists (else the whole run would be done before its refusal).
void check_outputs(const RunArgs& a, const runtime::FrameSource& source,
                   const profiles::LoadedProfiles& loaded) {
  std::vector<std::string> inputs = source.info().inputs;
  std::error_code ec;
  if (std::filesystem::is_regular_file(loaded.from, ec)) inputs.push_back(loaded.from);
  for (const std::string& output : {a.out, a.map_ply}) {
    if (output.empty()) continue;
    if (std::string why = output_overlaps_input(output, inputs); !why.empty()) {
      throw std::invalid_argument("run: " + why);
    }
  }
  if (!a.map_ply.empty()) {
    const std::filesystem::path folder =
        std::filesystem::absolute(a.map_ply, ec).parent_path();
    if (!std::filesystem::is_directory(folder, ec)) {
      throw std::invalid_argument("--map " + a.map_ply + ": no folder " + folder.string() +
                                  " to write it into");
    }
  }
}

void run(RunArgs a) {
  if (a.source.empty()) {
    std::printf("slamadapt run: no --source: the demo, i.e. %s\n", apply_demo_defaults(a).c_str());
  }
  a.request.battery = a.battery.empty() ? "sim" : a.battery;
  (void)runtime::resolve_run(a.request);  // bad options are refused before the source is opened
  if (a.threads) a.set.push_back("threads=" + std::to_string(*a.threads));
  // Threads made from here on (the source's, DDS's, the runtime's) start on the gate side's CPUs;
  // the SLAM side pins its own threads (RuntimeOptions::cpu_affinity).
  if (const std::string error = pin_this_thread(a.request.cpu_affinity.gate); !error.empty()) {
    throw std::runtime_error("--cpu-affinity: " + error);
  }

  runtime::SourceOptions so;
  so.playback = a.request.realtime ? runtime::PlaybackMode::kRealTime
                                   : runtime::PlaybackMode::kAsFastAsConsumed;
  so.speed = a.speed;
  if (a.request.max_stamp_step_s) so.max_realtime_gap_s = *a.request.max_stamp_step_s;
  so.load_colour = false;  // the runtime and the built-in SLAM use intensity and depth only
  if (a.max_frames > 0) so.max_frames = a.max_frames;
  std::unique_ptr<runtime::FrameSource> source = runtime::open_source(a.source, so);

  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline(a.pipeline);
  profiles::LoadedProfiles loaded = profiles::load_profiles(
      a.profiles, {pipeline->name(), pipeline->describe_params()},
      source->info().uri.empty() ? a.source : source->info().uri,  // a plain folder is tum:
      runtime::camera_of(source->info()));
  for (const auto& w : loaded.warnings) {
    std::fprintf(stderr, "slamadapt run: %s\n", w.to_string().c_str());
  }
  check_outputs(a, *source, loaded);
  const runtime::ResolvedRun resolved = runtime::resolve_run(a.request, loaded, source->info());
  for (const auto& w : resolved.warnings) std::fprintf(stderr, "slamadapt run: warning: %s\n", w.c_str());
  const bool default_profile = loaded.profiles.empty();  // --set below may add one
  apply_set(a.set, pipeline->describe_params(), loaded.profiles);

  std::shared_ptr<runtime::DdsBridge> bridge = make_bridge(a, loaded.profiles);
  std::unique_ptr<runtime::BatteryReader> battery =
      bridge && runtime::battery_from_dds(a.request.battery)
          ? std::make_unique<runtime::DdsBatteryReader>(bridge)
          : runtime::make_battery_reader(a.request.battery);
  runtime::Runtime rt(resolved.options, std::move(pipeline), std::move(loaded.profiles),
                      std::move(battery));
  std::optional<runtime::DdsAttachment> dds;
  if (bridge) dds.emplace(rt, bridge);
  runtime::RunReportOptions ro;
  ro.out_dir = a.out;
  ro.source = a.source;
  ro.pipeline = a.pipeline;
  ro.profiles_from = loaded.from;
  ro.default_profile = default_profile;
  ro.from_file = resolved.from_file;
  ro.plot = !a.no_plot;
  ro.map_ply = a.map_ply;
  ro.progress = !a.quiet;
  runtime::RunReport report(rt, ro);

  bool interrupted = false;
  const runtime::RunSummary summary = [&] {
    const StopSignals stop;
    runtime::RunSummary s = rt.run_source(*source, &stop.flag());
    interrupted = stop.flag().load();
    return s;
  }();
  if (dds) dds->stop();
  report.finish(summary, source.get(), interrupted);
  if (summary.stop_reason == runtime::StopReason::kSourceFailed ||
      summary.stop_reason == runtime::StopReason::kSlamFault ||
      summary.stop_reason == runtime::StopReason::kProfilesRefused) {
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
  add_run_options(cmd, *args);
  cmd->callback([args] { run(*args); });
}

}  // namespace slamadapt::cli
