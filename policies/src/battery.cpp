#include "slamadapt/policies/battery.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace slamadapt::policies {

void SimulatedBatteryOptions::validate() const {
  std::ostringstream out;
  if (!(std::isfinite(capacity_j) && capacity_j > 0.0)) {
    out << "SimulatedBatteryOptions.capacity_j = " << capacity_j << ": must be finite and > 0\n";
  }
  if (!(initial_state_of_charge >= 0.0 && initial_state_of_charge <= 1.0)) {
    out << "SimulatedBatteryOptions.initial_state_of_charge = " << initial_state_of_charge
        << ": must be in [0, 1]\n";
  }
  if (!(std::isfinite(idle_power_w) && idle_power_w >= 0.0)) {
    out << "SimulatedBatteryOptions.idle_power_w = " << idle_power_w
        << ": must be finite and >= 0\n";
  }
  if (!(std::isfinite(processing_power_w) && processing_power_w >= 0.0)) {
    out << "SimulatedBatteryOptions.processing_power_w = " << processing_power_w
        << ": must be finite and >= 0\n";
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  if (!text.empty()) throw std::invalid_argument("invalid simulated battery options:\n" + text);
}

double frame_energy_j(const SimulatedBatteryOptions& options,
                      std::optional<double> energy_j_per_frame, double time_per_frame_ms) {
  if (energy_j_per_frame && std::isfinite(*energy_j_per_frame) && *energy_j_per_frame >= 0.0) {
    return *energy_j_per_frame;
  }
  if (std::isfinite(time_per_frame_ms) && time_per_frame_ms > 0.0) {
    return time_per_frame_ms / 1000.0 * options.processing_power_w;
  }
  return 0.0;
}

SimulatedBattery::SimulatedBattery(SimulatedBatteryOptions options)
    : options_(options), depleted_at_s_(std::numeric_limits<double>::quiet_NaN()) {
  options_.validate();
  remaining_j_ = options_.capacity_j * options_.initial_state_of_charge;
}

void SimulatedBattery::drain(double energy_j) {
  const bool was_empty = remaining_j_ <= 0.0;
  remaining_j_ = std::max(0.0, remaining_j_ - energy_j);
  if (!was_empty && remaining_j_ <= 0.0) depleted_at_s_ = t_s_;
}

void SimulatedBattery::advance_to(double t_s) {
  if (!std::isfinite(t_s)) return;
  if (!has_time_) {
    has_time_ = true;
    t_s_ = t_s;
    if (remaining_j_ <= 0.0) depleted_at_s_ = t_s;
    return;
  }
  if (t_s <= t_s_) return;
  const double dt = t_s - t_s_;
  const double energy = options_.idle_power_w * dt;
  idle_energy_j_ += energy;
  if (remaining_j_ > 0.0 && energy > remaining_j_ && options_.idle_power_w > 0.0) {
    // Depleted inside this step: place the time of depletion where the charge reached 0.
    depleted_at_s_ = t_s_ + remaining_j_ / options_.idle_power_w;
    remaining_j_ = 0.0;
    t_s_ = t_s;
    return;
  }
  t_s_ = t_s;
  drain(energy);
}

void SimulatedBattery::consume_frame(double energy_j) {
  const double e = (std::isfinite(energy_j) && energy_j > 0.0) ? energy_j : 0.0;
  ++frames_;
  frame_energy_j_ += e;
  drain(e);
}

double SimulatedBattery::state_of_charge() const {
  return std::clamp(remaining_j_ / options_.capacity_j, 0.0, 1.0);
}

}  // namespace slamadapt::policies
