// Energy measured by the machine: Linux powercap (Intel RAPL and AMD's RAPL-compatible driver)
// energy counters, when the kernel exposes them and this process may read them; modelled otherwise.
//
//   /sys/class/powercap/intel-rapl:N/energy_uj            cumulative energy of package N, µJ
//   /sys/class/powercap/intel-rapl:N/max_energy_range_uj  the counter wraps to 0 after this value
//
// RaplEnergyMeter sums the top-level zones (`intel-rapl:N`, one per package; their sub-zones
// `intel-rapl:N:M` — core, uncore, dram — are parts of the package and are not added again). A
// reading is the energy since the meter was opened: per zone, the counter's advance since the last
// reading, plus max_energy_range_uj + 1 when it went backwards (one wrap; the counter of a 2-core
// package at ~15 W wraps after hours, so a reading every few seconds never misses one).
// The figure is the whole package's energy (every process on it), not this process's alone.
//
// Since Linux 5.10 (CVE-2020-8694) energy_uj is readable by root only; a meter that cannot read
// every counter is not opened (open_rapl() says why) and the caller falls back to a model
// (cpu seconds x watts, as the DSE does). "rapl" | "modelled" is what profile files and run
// summaries record as `energy_source`.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace slamadapt::runtime {

/// The standard powercap root.
inline constexpr const char* kPowercapRoot = "/sys/class/powercap";

/// The names recorded as `energy_source`.
inline constexpr const char* kEnergySourceRapl = "rapl";
inline constexpr const char* kEnergySourceModelled = "modelled";

class RaplEnergyMeter {
 public:
  /// Opens every top-level RAPL zone under `powercap_root` and reads its counters once. Returns
  /// nullptr, with the reason in `*why_not` (when given), when there is no zone, a counter cannot
  /// be read (permissions) or does not hold a number. Never throws.
  [[nodiscard]] static std::unique_ptr<RaplEnergyMeter> open(
      const std::string& powercap_root = kPowercapRoot, std::string* why_not = nullptr);

  /// Joules since open(), over all zones (handles one wrap per zone between two calls). Returns
  /// false and leaves `joules` unchanged when a counter became unreadable; error() says which.
  [[nodiscard]] bool read_j(double& joules);

  /// The zone folders summed (e.g. ".../intel-rapl:0").
  [[nodiscard]] const std::vector<std::string>& zones() const { return zone_dirs_; }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  RaplEnergyMeter() = default;
  struct Zone {
    std::string energy_path;
    std::uint64_t max_range_uj = 0;
    std::uint64_t last_uj = 0;
    std::uint64_t accumulated_uj = 0;  ///< advance since open
  };
  std::vector<Zone> zones_;
  std::vector<std::string> zone_dirs_;
  std::string error_;
};

/// Energy of a stretch of work: RAPL when readable, else modelled as the process's CPU time x
/// `cpu_power_w`. start() at the beginning, joules() at the end.
class EnergyMeasurement {
 public:
  /// Tries RAPL under `powercap_root`; `cpu_power_w` (>= 0) is the model's figure.
  explicit EnergyMeasurement(double cpu_power_w, const std::string& powercap_root = kPowercapRoot);
  void start();
  /// Joules since start() (RAPL: the packages'; modelled: CPU seconds of this process x watts).
  /// A RAPL counter that fails mid-way makes this measurement modelled from then on (source()
  /// says so).
  [[nodiscard]] double joules();
  /// kEnergySourceRapl or kEnergySourceModelled.
  [[nodiscard]] const char* source() const;
  /// Why RAPL is not used ("" when it is).
  [[nodiscard]] const std::string& why_modelled() const { return why_modelled_; }

 private:
  double cpu_power_w_;
  std::string why_modelled_;  ///< before rapl_: open() writes it while rapl_ is initialised
  std::unique_ptr<RaplEnergyMeter> rapl_;
  double rapl_start_j_ = 0.0;
  double cpu_start_s_ = 0.0;
};

/// CPU time of this process (all threads, user + system), seconds.
[[nodiscard]] double process_cpu_seconds();

}  // namespace slamadapt::runtime
