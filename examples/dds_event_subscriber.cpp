// Follow a running slamadapt over DDS: print every adaptation event (profile switches with their
// reason and divergence, command answers) and the active profile when it changes.
//
//   example_dds_event_subscriber [DOMAIN [NAMESPACE [CYCLONE_XML]]]
//
// A late start is fine: the state and the last events are transient-local, so they arrive at once.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "slamadapt/runtime/dds/dds_clients.hpp"

int main(int argc, char** argv) {
  using namespace slamadapt::runtime;
  DdsMonitorOptions options;
  options.dds.domain_id = argc > 1 ? std::atoi(argv[1]) : 0;  // always explicit
  options.dds.ns = argc > 2 ? argv[2] : "";
  options.dds.config_file = argc > 3 ? argv[3] : "";
  try {
    DdsMonitor monitor(options);
    std::string profile;
    monitor.on_state([&](const RuntimeState& s) {
      if (s.active_profile.view() != profile) {
        profile = s.active_profile.str();
        std::printf("state: profile '%s', tau_I %.3f, battery %.0f%%, %llu frames in\n",
                    profile.c_str(), s.tau_I, 100.0 * s.battery_soc,
                    static_cast<unsigned long long>(s.counters.frames_in));
      }
    });
    monitor.on_event([](const AdaptationEvent& e) {
      std::printf("event #%llu %s: %s -> %s (delta_I %.3f, delta_D %.3f) %s\n",
                  static_cast<unsigned long long>(e.sequence), std::string(to_string(e.kind)).c_str(),
                  e.from_profile.c_str(), e.to_profile.c_str(), e.delta_I, e.delta_D,
                  e.reason.c_str());
    });
    std::printf("listening on domain %d, topics %s...\n", options.dds.domain_id,
                options.dds.topic("*").c_str());
    while (true) monitor.poll(std::chrono::milliseconds(200));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_dds_event_subscriber: %s\n", e.what());
    return 1;
  }
}
