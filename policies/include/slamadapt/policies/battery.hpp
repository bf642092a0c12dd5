// Simulated battery: a pure model of charge that drains by an idle power draw over time plus an
// energy cost per processed frame, so that what the runtime decides changes the battery it sees.
//
//   E(t) = E(t0) - idle_power_w * (t - t0) - sum over processed frames of energy_j(frame)
//   state_of_charge = clamp(E / capacity_j, 0, 1)
//
// The per-frame energy comes from the active profile: its measured energy per frame when known,
// else its time per frame times `processing_power_w` (frame_energy_j()). Time is the caller's clock
// (a stream's timestamps in a replay, wall time live); it never runs backwards here (an earlier time
// is ignored). No I/O: the readers of real batteries live in runtime (battery_reader.hpp). Not
// synchronised: one thread (in the runtime, the gate thread, through its battery reader). Model and
// readers: docs/policies.md, "Battery".
#pragma once

#include <optional>
#include <string>

namespace slamadapt::policies {

struct SimulatedBatteryOptions {
  /// Usable energy of a full battery, joules (> 0). Default: a small 10 Wh pack, 36 kJ.
  double capacity_j = 36000.0;
  /// State of charge at the start, in [0, 1].
  double initial_state_of_charge = 1.0;
  /// Draw while idle (sensors, board, radio), watts (>= 0).
  double idle_power_w = 2.0;
  /// Extra draw while SLAM processes a frame, watts (>= 0); used when a profile has no measured
  /// energy per frame: energy = time_per_frame_ms / 1000 * processing_power_w.
  double processing_power_w = 5.0;

  /// Throws std::invalid_argument with one line per broken rule.
  void validate() const;
};

/// Energy in joules to process one frame with a profile that measured `energy_j_per_frame`
/// (preferred when set and finite) or `time_per_frame_ms` (times processing_power_w).
/// Non-finite or negative inputs count as 0.
[[nodiscard]] double frame_energy_j(const SimulatedBatteryOptions& options,
                                    std::optional<double> energy_j_per_frame,
                                    double time_per_frame_ms);

class SimulatedBattery {
 public:
  /// Throws std::invalid_argument with validate()'s message when `options` are invalid.
  explicit SimulatedBattery(SimulatedBatteryOptions options);

  /// Drains the idle draw from the last time seen up to `t_s`. The first call only sets the clock.
  /// A time earlier than the last one is ignored. No allocation, no throw.
  void advance_to(double t_s);

  /// Drains the energy of one processed frame (joules; negative or non-finite counts as 0).
  void consume_frame(double energy_j);

  /// Remaining energy / capacity, in [0, 1].
  [[nodiscard]] double state_of_charge() const;
  [[nodiscard]] double remaining_j() const { return remaining_j_; }
  [[nodiscard]] bool depleted() const { return remaining_j_ <= 0.0; }

  /// Energy drawn so far, split by cause (joules). The sum may exceed the initial charge: the model
  /// keeps counting after depletion (remaining_j stays at 0) so that a run can report what it used.
  [[nodiscard]] double idle_energy_j() const { return idle_energy_j_; }
  [[nodiscard]] double frame_energy_j() const { return frame_energy_j_; }
  [[nodiscard]] double energy_used_j() const { return idle_energy_j_ + frame_energy_j_; }
  [[nodiscard]] long frames_consumed() const { return frames_; }
  /// Time at which the charge first reached 0 (NaN while not depleted).
  [[nodiscard]] double depleted_at_s() const { return depleted_at_s_; }

  [[nodiscard]] const SimulatedBatteryOptions& options() const { return options_; }

 private:
  void drain(double energy_j);

  SimulatedBatteryOptions options_;
  double remaining_j_ = 0.0;
  double idle_energy_j_ = 0.0;
  double frame_energy_j_ = 0.0;
  long frames_ = 0;
  bool has_time_ = false;
  double t_s_ = 0.0;
  double depleted_at_s_;
};

}  // namespace slamadapt::policies
