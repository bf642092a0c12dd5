// Publish a draining battery as ROS 2 sensor_msgs/BatteryState (or PX4's battery_status layout),
// the way a power monitor or a flight controller would, so a slamadapt runtime's gate follows it.
//
//   example_dds_battery_publisher [DOMAIN [ros2|px4 [START_SOC [CYCLONE_XML]]]]
//
// Publishes at 2 Hz on rt/battery_state (ROS 2) or rt/fmu/out/battery_status (PX4), losing 1% of
// charge per second from START_SOC (default 1.0) down to 0.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>

#include "slamadapt/runtime/dds/dds_clients.hpp"

int main(int argc, char** argv) {
  using namespace slamadapt::runtime;
  DdsOptions dds;
  dds.domain_id = argc > 1 ? std::atoi(argv[1]) : 0;
  const bool px4 = argc > 2 && std::string(argv[2]) == "px4";
  double soc = argc > 3 ? std::atof(argv[3]) : 1.0;
  dds.config_file = argc > 4 ? argv[4] : "";
  try {
    DdsBatteryPublisher publisher(dds, px4 ? BatteryInput::kPx4BatteryStatus
                                           : BatteryInput::kRos2BatteryState);
    std::printf("publishing on %s (domain %d)\n", publisher.topic().c_str(), dds.domain_id);
    const auto start = std::chrono::steady_clock::now();
    while (soc > 0.0) {
      BatterySample s;
      s.soc = soc;
      s.voltage_v = 12.0 + 4.8 * soc;  // a 4S pack, roughly
      s.stamp_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      publisher.publish(s);
      std::printf("soc %.2f\n", soc);
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      soc -= 0.005;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_dds_battery_publisher: %s\n", e.what());
    return 1;
  }
  return 0;
}
