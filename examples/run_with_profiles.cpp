// Load a Pareto profile file, run a source through the runtime, print the adaptation events.
//
//   example_run_with_profiles [PROFILES] [SOURCE]
// PROFILES: a profile file, a folder of them, or "" for the shipped files (default "");
// SOURCE: any source string (default synthetic:alternating, calm and fast motion in turns).
//
// This is the library's path from a profile file to a running runtime: profiles::load_profiles
// validates the file against the pipeline (every problem at once, with file, line and key) and
// returns the profiles as the runtime takes them.
#include <cstdio>
#include <memory>
#include <string>

#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"

int main(int argc, char** argv) {
  namespace rt = slamadapt::runtime;
  const std::string profiles_spec = argc > 1 ? argv[1] : "";
  const std::string source_uri = argc > 2 ? argv[2] : "synthetic:alternating?frames=120";
  try {
    auto pipeline = slamadapt::slam::make_pipeline("kinfu");
    const slamadapt::profiles::LoadedProfiles loaded = slamadapt::profiles::load_profiles(
        profiles_spec, {pipeline->name(), pipeline->describe_params()}, source_uri);
    for (const auto& w : loaded.warnings) std::printf("warning: %s\n", w.to_string().c_str());
    std::printf("profiles: %s (%zu)\n", loaded.from.c_str(), loaded.profiles.size());
    for (const auto& p : loaded.profiles) {
      std::printf("  %-16s bound (%.3g, %.3g)  ATE %.4f m  %.1f ms/frame\n", p.name.c_str(),
                  p.ms_bound.intensity, p.ms_bound.depth, p.metrics.ate_m,
                  p.metrics.time_per_frame_ms);
    }

    rt::RuntimeOptions options;
    options.block_when_full = true;  // offline: every frame is gated, every kept frame processed
    rt::Runtime runtime(options, std::move(pipeline), loaded.profiles,
                        rt::make_fixed_battery(1.0));
    auto observer = std::make_shared<rt::CallbackObserver>();
    observer->event = [](const rt::AdaptationEvent& e) {
      const std::string to = e.to_profile.empty() ? "" : "-> " + e.to_profile + ": ";
      std::printf("t=%.2f %-16s %s%s\n", e.t_s, std::string(rt::to_string(e.kind)).c_str(),
                  to.c_str(), e.reason.c_str());
    };
    runtime.add_observer(observer);

    auto source = rt::open_source(source_uri);
    const rt::RunSummary s = runtime.run_source(*source);
    std::printf("%llu frames in, %llu kept, %llu processed, %llu switches; final profile %s\n",
                (unsigned long long)s.counters.frames_in,
                (unsigned long long)s.counters.kept_by_gate,
                (unsigned long long)s.counters.processed,
                (unsigned long long)s.counters.profile_switches, s.final_profile.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_run_with_profiles: %s\n", e.what());
    return 1;
  }
}
