// Fuzz target for battery inputs from outside: the scripted battery's CSV file ("t_s,state_of_charge")
// and the `--battery` spec strings fixed:<level> and sim:key=value,... (sysfs and script: name
// files and are left out: they would read whatever path the input names). Anything that loads must
// read a state of charge in [0, 1] at every time, before, between and after the rows.
// Input: the CSV text; if it has a NUL, the part after it is also tried as a spec.
// CTest replays corpus/battery_csv/*.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"

namespace {

using slamadapt::runtime::BatteryReader;

void check_reading(BatteryReader& reader, double t_s) {
  const auto reading = reader.read(t_s);
  if (!(reading.state_of_charge >= 0.0 && reading.state_of_charge <= 1.0)) {
    std::fprintf(stderr, "%s: state of charge %g at t=%g is outside [0, 1]\n",
                 reader.describe().c_str(), reading.state_of_charge, t_s);
    std::abort();
  }
}

// The times the CSV names (every number before a comma), their midpoints and the extremes.
std::vector<double> probe_times(std::string_view text) {
  std::vector<double> times;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line) && times.size() < 64) {
    const auto comma = line.find(',');
    if (comma == std::string::npos) continue;
    char* end = nullptr;
    const std::string field = line.substr(0, comma);
    const double t = std::strtod(field.c_str(), &end);
    if (end != field.c_str() && std::isfinite(t)) {
      if (!times.empty()) times.push_back(times.back() / 2 + t / 2);
      times.push_back(t);
    }
  }
  for (const double t : {0.0, -1e308, 1e308, std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    times.push_back(t);
  }
  return times;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = slamadapt::fuzz::split_input(data, size, '\0', 2);
  const auto path = slamadapt::fuzz::ScratchDir::get().write("levels.csv", parts[0]);
  try {
    const auto reader = slamadapt::runtime::make_scripted_battery(path.string());
    for (const double t : probe_times(parts[0])) check_reading(*reader, t);
  } catch (const std::runtime_error&) {
  }

  if (parts.size() < 2) return 0;
  const std::string spec(parts[1]);
  if (spec.rfind("fixed", 0) != 0 && spec.rfind("sim", 0) != 0) return 0;
  try {
    const auto reader = slamadapt::runtime::make_battery_reader(spec);
    // A simulated battery drains with time and with processed frames, and never leaves [0, 1].
    double t_s = 0.0;
    for (int k = 0; k < 8; ++k, t_s += 1000.0) {
      check_reading(*reader, t_s);
      reader->on_frame_processed(t_s, 50.0 * k);
    }
    check_reading(*reader, 1e308);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
