// Battery: the simulated model (policies).
#include <gtest/gtest.h>

#include <stdexcept>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <vector>

#include "slamadapt/policies/battery.hpp"

namespace slamadapt {
namespace {

using policies::SimulatedBattery;
using policies::SimulatedBatteryOptions;

SimulatedBatteryOptions small_pack() {
  SimulatedBatteryOptions o;
  o.capacity_j = 100.0;
  o.initial_state_of_charge = 1.0;
  o.idle_power_w = 2.0;
  o.processing_power_w = 10.0;
  return o;
}

TEST(SimulatedBattery, DrainsIdlePowerOverTime) {
  SimulatedBattery b(small_pack());
  b.advance_to(5.0);  // first call only sets the clock
  EXPECT_DOUBLE_EQ(b.state_of_charge(), 1.0);
  b.advance_to(15.0);  // 10 s * 2 W = 20 J
  EXPECT_DOUBLE_EQ(b.remaining_j(), 80.0);
  EXPECT_DOUBLE_EQ(b.state_of_charge(), 0.8);
  EXPECT_DOUBLE_EQ(b.idle_energy_j(), 20.0);
}

TEST(SimulatedBattery, DrainsEnergyOfEveryProcessedFrame) {
  SimulatedBattery b(small_pack());
  for (int i = 0; i < 10; ++i) b.consume_frame(1.5);
  EXPECT_DOUBLE_EQ(b.remaining_j(), 85.0);
  EXPECT_EQ(b.frames_consumed(), 10);
  EXPECT_DOUBLE_EQ(b.frame_energy_j(), 15.0);
  b.consume_frame(-3.0);  // nonsense costs nothing
  b.consume_frame(std::numeric_limits<double>::quiet_NaN());
  EXPECT_DOUBLE_EQ(b.remaining_j(), 85.0);
}

TEST(SimulatedBattery, FrameEnergyPrefersMeasuredEnergyElseTimeTimesPower) {
  const SimulatedBatteryOptions o = small_pack();
  EXPECT_DOUBLE_EQ(policies::frame_energy_j(o, 0.3, 50.0), 0.3);
  EXPECT_DOUBLE_EQ(policies::frame_energy_j(o, std::nullopt, 50.0), 0.5);  // 0.05 s * 10 W
  EXPECT_DOUBLE_EQ(policies::frame_energy_j(o, std::nullopt, -1.0), 0.0);
}

TEST(SimulatedBattery, DepletionTimeIsWhereTheChargeReachedZero) {
  SimulatedBatteryOptions o = small_pack();
  o.capacity_j = 10.0;
  o.idle_power_w = 1.0;
  SimulatedBattery b(o);
  b.advance_to(0.0);
  EXPECT_TRUE(std::isnan(b.depleted_at_s()));
  b.advance_to(25.0);
  EXPECT_TRUE(b.depleted());
  EXPECT_DOUBLE_EQ(b.depleted_at_s(), 10.0);
  EXPECT_DOUBLE_EQ(b.state_of_charge(), 0.0);
  EXPECT_DOUBLE_EQ(b.energy_used_j(), 25.0);  // counting goes on after depletion
}

TEST(SimulatedBattery, EarlierTimeIsIgnored) {
  SimulatedBattery b(small_pack());
  b.advance_to(10.0);
  b.advance_to(12.0);
  b.advance_to(3.0);
  b.advance_to(12.5);
  EXPECT_DOUBLE_EQ(b.remaining_j(), 95.0);
}

TEST(SimulatedBattery, FewerProcessedFramesLastLonger) {
  // The same stream at 30 Hz, processing every frame vs one in three.
  auto lifetime_s = [](int keep_one_in) {
    SimulatedBatteryOptions o = small_pack();
    o.capacity_j = 500.0;
    SimulatedBattery b(o);
    for (int f = 0; f < 1000000 && !b.depleted(); ++f) {
      const double t = f / 30.0;
      b.advance_to(t);
      if (f % keep_one_in == 0) b.consume_frame(policies::frame_energy_j(o, std::nullopt, 30.0));
    }
    return b.depleted_at_s();
  };
  const double every = lifetime_s(1);
  const double third = lifetime_s(3);
  // Every frame: 2 W + 30 * 0.3 J/s = 11 W -> ~45 s; one in three: 2 + 3 = 5 W -> ~100 s.
  EXPECT_NEAR(every, 500.0 / 11.0, 0.1);
  EXPECT_NEAR(third, 500.0 / 5.0, 0.2);
}

TEST(SimulatedBattery, ValidateNamesBrokenOptions) {
  SimulatedBatteryOptions o;
  o.capacity_j = 0.0;
  o.initial_state_of_charge = 1.2;
  std::string problems;
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    problems = e.what();
  }
  EXPECT_NE(problems.find("capacity_j"), std::string::npos);
  EXPECT_NE(problems.find("initial_state_of_charge"), std::string::npos);
  EXPECT_THROW(SimulatedBattery{o}, std::invalid_argument);
  EXPECT_NO_THROW(SimulatedBatteryOptions{}.validate());
}

}  // namespace
}  // namespace slamadapt
