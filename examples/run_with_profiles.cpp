// Load a profile file, run a source through the runtime as `slamadapt run --profiles PROFILES
// --source SOURCE -o OUT` does, print the adaptation events. The same library calls as the
// program, so the same frames are kept and the same switches made (tests/integration checks it).
//
//   example_run_with_profiles [PROFILES] [SOURCE] [OUT]
// PROFILES: a profile file, a folder of them, or "" for the shipped files (default "");
// SOURCE: any source string (default synthetic:alternating, calm and fast motion in turns);
// OUT: an output folder (trajectory, frames.csv, events.jsonl, summary.json, plot.png; default none).
#include <cstdio>
#include <memory>
#include <string>

#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/report/run_report.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"

int main(int argc, char** argv) {
  namespace rt = slamadapt::runtime;
  const std::string profiles_spec = argc > 1 ? argv[1] : "";
  const std::string source_uri = argc > 2 ? argv[2] : "synthetic:alternating?frames=120";
  const std::string out_dir = argc > 3 ? argv[3] : "";
  try {
    auto source = rt::open_source(source_uri);
    auto pipeline = slamadapt::slam::make_pipeline("kinfu");
    // Validates the file against the pipeline (every problem at once, with file, line and key).
    slamadapt::profiles::LoadedProfiles loaded = slamadapt::profiles::load_profiles(
        profiles_spec, {pipeline->name(), pipeline->describe_params()}, source->info().uri,
        rt::camera_of(source->info()));
    for (const auto& w : loaded.warnings) std::printf("warning: %s\n", w.to_string().c_str());

    rt::RunRequest request;  // what `slamadapt run` takes as flags; unset: the file's, else default
    const rt::ResolvedRun run = rt::resolve_run(request, loaded, source->info());
    for (const auto& w : run.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    for (const auto& taken : run.from_file) std::printf("from the profile file: %s\n", taken.c_str());

    rt::Runtime runtime(run.options, std::move(pipeline), loaded.profiles,
                        rt::make_battery_reader(request.battery));
    auto observer = std::make_shared<rt::CallbackObserver>();
    observer->event = [](const rt::AdaptationEvent& e) {
      const std::string to = e.to_profile.empty() ? "" : "-> " + e.to_profile + ": ";
      std::printf("t=%.2f %-16s %s%s\n", e.t_s, std::string(rt::to_string(e.kind)).c_str(),
                  to.c_str(), e.reason.c_str());
    };
    runtime.add_observer(observer);
    rt::RunReportOptions ro;  // the files of `slamadapt run -o OUT` and its printed summary
    ro.out_dir = out_dir;
    ro.source = source_uri;
    ro.profiles_from = loaded.from;
    ro.default_profile = loaded.profiles.empty();
    ro.from_file = run.from_file;
    ro.progress = false;
    rt::RunReport report(runtime, ro);
    report.finish(runtime.run_source(*source), source.get());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_run_with_profiles: %s\n", e.what());
    return 1;
  }
}
