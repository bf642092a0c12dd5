// Battery readers: where the frame gate's state of charge comes from.
//
// A BatteryReader turns some source of battery state into a state of charge b in [0, 1]:
//   - Linux sysfs power_supply (capacity in %, or energy_now/energy_full, or charge_now/charge_full),
//   - a fixed level,
//   - a scripted level over time (CSV "t_s,state_of_charge", linear in between, held after the end),
//   - the simulated battery (policies::SimulatedBattery): drains by an idle draw plus the energy of
//     every processed frame that the runtime reports with on_frame_processed().
// A reader never throws from read(): when its source fails (unreadable file, garbage, a value that
// has not been refreshed within `stale_after_s`), the reading is the documented conservative
// fallback level kFallbackStateOfCharge with status kFallback and a note saying why, so that the
// gate saves energy while the κ cap keeps tracking safe. Construction (bad paths, bad CSV) throws.
//
// Thread-safety: a reader is used by one thread (the runtime's gate thread). read() does not
// allocate in the steady state (the sysfs reader polls with POSIX read() into a fixed buffer, at
// most every `poll_period_s`).
#pragma once

#include <memory>
#include <string>

#include "slamadapt/policies/battery.hpp"

namespace slamadapt::runtime {

/// Level assumed when a reader has no valid reading: a low battery, so the gate drops more (saves
/// energy) while the κ cap of the active profile keeps tracking safe.
inline constexpr double kFallbackStateOfCharge = 0.25;

enum class BatteryStatus {
  kOk,        ///< a fresh, valid reading
  kFallback,  ///< no valid reading (never had one, failing, or stale): kFallbackStateOfCharge
};

struct BatteryReading {
  double state_of_charge = kFallbackStateOfCharge;  ///< b in [0, 1]
  BatteryStatus status = BatteryStatus::kFallback;
  /// Static text (no allocation): why the reading fell back; "" when status is kOk. The reader's
  /// last_error() has the details (file, value).
  const char* note = "";
};

class BatteryReader {
 public:
  virtual ~BatteryReader() = default;

  /// State of charge at time t_s (the runtime's clock: stream time in replays, wall time live).
  /// Never throws; no allocation in the steady state.
  [[nodiscard]] virtual BatteryReading read(double t_s) = 0;

  /// The runtime reports every frame SLAM processed with the energy it cost (joules, e.g.
  /// policies::frame_energy_j of the active profile). Only the simulated battery uses it.
  virtual void on_frame_processed(double /*t_s*/, double /*energy_j*/) {}

  /// One line for logs and summaries, e.g. "sysfs:/sys/class/power_supply/BAT0 (capacity)".
  [[nodiscard]] virtual std::string describe() const = 0;

  /// Details of the last failure ("" if none), for the event log; set only when a failure starts,
  /// so reading it does not allocate per frame.
  [[nodiscard]] virtual std::string last_error() const { return {}; }

  /// Energy drawn so far (joules) when the reader knows it (the simulated battery), else NaN.
  [[nodiscard]] virtual double energy_used_j() const;
};

/// A constant level, e.g. for a bench run. Throws std::invalid_argument unless level is in [0, 1].
[[nodiscard]] std::unique_ptr<BatteryReader> make_fixed_battery(double state_of_charge);

struct SysfsBatteryOptions {
  /// The power_supply folder, e.g. /sys/class/power_supply/BAT0. Empty: the first folder under
  /// /sys/class/power_supply whose `type` is "Battery".
  std::string path;
  double poll_period_s = 1.0;  ///< at most one read of the files per period (> 0)
  double stale_after_s = 10.0; ///< no valid reading for this long: fallback (> poll_period_s)
  void validate() const;  ///< throws std::invalid_argument, one line per broken rule
};

/// Reads capacity (%), else energy_now/energy_full, else charge_now/charge_full. Throws
/// std::runtime_error when no battery folder is found or none of those files is readable at start.
[[nodiscard]] std::unique_ptr<BatteryReader> make_sysfs_battery(const SysfsBatteryOptions& options);

/// Scripted level: a CSV file with a header line and rows "t_s,state_of_charge" (t_s strictly
/// increasing, levels in [0, 1]; '#' comments and blank lines ignored). Before the first row: the
/// first level; after the last: the last level. Throws std::runtime_error naming file and line.
[[nodiscard]] std::unique_ptr<BatteryReader> make_scripted_battery(const std::string& csv_path);

/// The simulated battery of policies, driven by the runtime's processed frames.
[[nodiscard]] std::unique_ptr<BatteryReader> make_simulated_battery(
    const policies::SimulatedBatteryOptions& options);

/// The options of a "sim[:key=value,...]" spec (keys capacity_j, initial, idle_w, processing_w;
/// defaults for the others), validated. Throws std::invalid_argument naming the spec and the key.
[[nodiscard]] policies::SimulatedBatteryOptions parse_simulated_battery(const std::string& spec);

/// The spec parse_simulated_battery reads back as `options`, every key given
/// ("sim:capacity_j=120,initial=1,idle_w=2,processing_w=5").
[[nodiscard]] std::string to_string(const policies::SimulatedBatteryOptions& options);

/// Builds a reader from a command-line spec:
///   "sim" | "sim:capacity_j=36000,initial=1,idle_w=2,processing_w=5" (any subset of the keys)
///   "fixed:0.6" | "sysfs" | "sysfs:/sys/class/power_supply/BAT1" | "script:levels.csv"
/// Throws std::invalid_argument with a one-line reason on a bad spec.
[[nodiscard]] std::unique_ptr<BatteryReader> make_battery_reader(const std::string& spec);

}  // namespace slamadapt::runtime
