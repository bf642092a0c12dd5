// Battery readers: fixed, scripted CSV, sysfs power_supply on a fake folder, the simulated wrapper,
// the --battery spec, and fallbacks.
#include "alloc_counter.hpp"  // first: replaces operator new/delete for this program

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <vector>

#include "slamadapt/policies/battery.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "test_data.hpp"

using slamadapt::test::g_allocations;

namespace slamadapt {
namespace {

using policies::SimulatedBattery;
using policies::SimulatedBatteryOptions;
using runtime::BatteryStatus;
using runtime::kFallbackStateOfCharge;

SimulatedBatteryOptions small_pack() {
  SimulatedBatteryOptions o;
  o.capacity_j = 100.0;
  o.idle_power_w = 2.0;
  o.processing_power_w = 10.0;
  return o;
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
}
TEST(BatteryReader, FixedLevel) {
  auto r = runtime::make_fixed_battery(0.4);
  const runtime::BatteryReading reading = r->read(123.0);
  EXPECT_DOUBLE_EQ(reading.state_of_charge, 0.4);
  EXPECT_EQ(reading.status, BatteryStatus::kOk);
  EXPECT_THROW(runtime::make_fixed_battery(1.5), std::invalid_argument);
  EXPECT_TRUE(std::isnan(r->energy_used_j()));
}

TEST(BatteryReader, ScriptedLevelInterpolatesAndHoldsTheEnds) {
  const auto dir = test::scratch_dir("script");
  write_file(dir / "levels.csv", "t_s,state_of_charge\n# a comment\n10,1.0\n\n20,0.5\n40,0.1\n");
  auto r = runtime::make_scripted_battery((dir / "levels.csv").string());
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, 1.0);
  EXPECT_DOUBLE_EQ(r->read(15.0).state_of_charge, 0.75);
  EXPECT_DOUBLE_EQ(r->read(30.0).state_of_charge, 0.3);
  EXPECT_DOUBLE_EQ(r->read(99.0).state_of_charge, 0.1);
  EXPECT_EQ(r->read(99.0).status, BatteryStatus::kOk);
}

TEST(BatteryReader, ScriptedLevelStaysInRangeWhenRowsAreFarApart) {
  // The rows' time difference overflows to inf; inf / inf was a NaN state of charge (found by
  // fuzz_battery_csv; corpus/battery_csv/huge_span.csv).
  const auto dir = test::scratch_dir("script_span");
  write_file(dir / "levels.csv", "t_s,state_of_charge\n-1.7e308,0\n1.7e308,1\n");
  auto r = runtime::make_scripted_battery((dir / "levels.csv").string());
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, 0.5);
  const double late = r->read(1e308).state_of_charge;
  EXPECT_GE(late, 0.5);
  EXPECT_LE(late, 1.0);
}

TEST(BatteryReader, ScriptedFileErrorsNameFileAndLine) {
  const auto dir = test::scratch_dir("script_bad");
  const auto path = (dir / "bad.csv").string();
  auto message_for = [&](const std::string& text) -> std::string {
    write_file(path, text);
    try {
      (void)runtime::make_scripted_battery(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message_for("t_s,soc\n0,1\n5,1.2\n").find("bad.csv:3: state_of_charge must be in [0, 1]"),
            std::string::npos);
  EXPECT_NE(message_for("t_s,soc\n0,1\n0,0.5\n").find(":3: t_s must be strictly increasing"),
            std::string::npos);
  EXPECT_NE(message_for("t_s,soc\n0,1\nten,0.5\n").find(":3: expected"), std::string::npos);
  EXPECT_NE(message_for("t_s,soc\n").find("no data rows"), std::string::npos);
  EXPECT_NE(message_for("").find("no data rows"), std::string::npos);
  EXPECT_THROW((void)runtime::make_scripted_battery((dir / "missing.csv").string()),
               std::runtime_error);
}

TEST(BatteryReader, SysfsCapacityInPercent) {
  const auto dir = test::scratch_dir("sysfs_capacity");
  write_file(dir / "capacity", "73\n");
  runtime::SysfsBatteryOptions o;
  o.path = dir.string();
  auto r = runtime::make_sysfs_battery(o);
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, 0.73);
  EXPECT_NE(r->describe().find("capacity"), std::string::npos);
}

TEST(BatteryReader, SysfsEnergyAndChargeRatios) {
  const auto energy = test::scratch_dir("sysfs_energy");
  write_file(energy / "energy_now", "25000000\n");
  write_file(energy / "energy_full", "50000000\n");
  runtime::SysfsBatteryOptions o;
  o.path = energy.string();
  EXPECT_DOUBLE_EQ(runtime::make_sysfs_battery(o)->read(0.0).state_of_charge, 0.5);
  const auto charge = test::scratch_dir("sysfs_charge");
  write_file(charge / "charge_now", "900000\n");
  write_file(charge / "charge_full", "3600000\n");
  o.path = charge.string();
  EXPECT_DOUBLE_EQ(runtime::make_sysfs_battery(o)->read(0.0).state_of_charge, 0.25);
}

TEST(BatteryReader, SysfsFailingReaderGoesStaleThenFallsBackAndRecovers) {
  const auto dir = test::scratch_dir("sysfs_stale");
  write_file(dir / "capacity", "80\n");
  runtime::SysfsBatteryOptions o;
  o.path = dir.string();
  o.poll_period_s = 1.0;
  o.stale_after_s = 3.0;
  auto r = runtime::make_sysfs_battery(o);
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, 0.8);
  write_file(dir / "capacity", "garbage\n");
  const runtime::BatteryReading recent = r->read(1.0);  // failed poll, last value still fresh
  EXPECT_EQ(recent.status, BatteryStatus::kOk);
  EXPECT_DOUBLE_EQ(recent.state_of_charge, 0.8);
  EXPECT_NE(r->last_error().find("capacity"), std::string::npos);
  const runtime::BatteryReading stale = r->read(3.5);
  EXPECT_EQ(stale.status, BatteryStatus::kFallback);
  EXPECT_DOUBLE_EQ(stale.state_of_charge, kFallbackStateOfCharge);
  EXPECT_STREQ(stale.note, "stale reading");
  write_file(dir / "capacity", "60\n");
  const runtime::BatteryReading back = r->read(4.5);
  EXPECT_EQ(back.status, BatteryStatus::kOk);
  EXPECT_DOUBLE_EQ(back.state_of_charge, 0.6);
}

TEST(BatteryReader, SysfsPollsAtMostOncePerPeriod) {
  const auto dir = test::scratch_dir("sysfs_poll");
  write_file(dir / "capacity", "50\n");
  runtime::SysfsBatteryOptions o;
  o.path = dir.string();
  o.poll_period_s = 1.0;
  auto r = runtime::make_sysfs_battery(o);
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, 0.5);
  write_file(dir / "capacity", "40\n");
  EXPECT_DOUBLE_EQ(r->read(0.5).state_of_charge, 0.5);
  EXPECT_DOUBLE_EQ(r->read(1.0).state_of_charge, 0.4);
}

TEST(BatteryReader, SysfsWithoutReadableFilesIsRejectedAtStart) {
  const auto dir = test::scratch_dir("sysfs_empty");
  runtime::SysfsBatteryOptions o;
  o.path = dir.string();
  EXPECT_THROW((void)runtime::make_sysfs_battery(o), std::runtime_error);
  write_file(dir / "capacity", "-5\n");  // readable as a number but never valid: fallback
  auto r = runtime::make_sysfs_battery(o);
  EXPECT_EQ(r->read(0.0).status, BatteryStatus::kFallback);
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, kFallbackStateOfCharge);
}

TEST(BatteryReader, SimulatedReaderDrainsByReportedFrames) {
  auto r = runtime::make_simulated_battery(small_pack());
  EXPECT_DOUBLE_EQ(r->read(0.0).state_of_charge, 1.0);
  for (int i = 1; i <= 10; ++i) r->on_frame_processed(0.1 * i, 1.0);  // 10 J frames + 2 J idle
  EXPECT_NEAR(r->read(1.0).state_of_charge, 0.88, 1e-12);
  EXPECT_NEAR(r->energy_used_j(), 12.0, 1e-12);
}

TEST(BatteryReader, SpecBuildsEveryKindAndRejectsBadOnes) {
  EXPECT_DOUBLE_EQ(runtime::make_battery_reader("fixed:0.3")->read(0).state_of_charge, 0.3);
  auto sim = runtime::make_battery_reader("sim:capacity_j=50,initial=0.5,idle_w=0");
  EXPECT_DOUBLE_EQ(sim->read(0).state_of_charge, 0.5);
  EXPECT_NE(sim->describe().find("capacity_j=50"), std::string::npos);
  EXPECT_NO_THROW((void)runtime::make_battery_reader("sim"));
  const auto dir = test::scratch_dir("spec");
  write_file(dir / "capacity", "20\n");
  EXPECT_DOUBLE_EQ(runtime::make_battery_reader("sysfs:" + dir.string())->read(0).state_of_charge,
                   0.2);
  for (const char* bad : {"fixed", "fixed:2", "sim:capacity=5", "sim:idle_w=-1", "sim:x", "nuclear",
                          "script:"}) {
    EXPECT_THROW((void)runtime::make_battery_reader(bad), std::invalid_argument) << bad;
  }
}

TEST(BatteryReader, ReadDoesNotAllocateInTheSteadyState) {
  const auto dir = test::scratch_dir("alloc");
  write_file(dir / "capacity", "55\n");
  write_file(dir / "levels.csv", "t_s,b\n0,1\n100,0\n");
  runtime::SysfsBatteryOptions o;
  o.path = dir.string();
  o.poll_period_s = 0.05;  // many real polls in the loop below
  std::vector<std::unique_ptr<runtime::BatteryReader>> readers;
  readers.push_back(runtime::make_sysfs_battery(o));
  readers.push_back(runtime::make_scripted_battery((dir / "levels.csv").string()));
  readers.push_back(runtime::make_simulated_battery(small_pack()));
  readers.push_back(runtime::make_fixed_battery(0.5));
  for (auto& r : readers) (void)r->read(0.0);
  static std::vector<int>* volatile probe = nullptr;
  const long probe_before = g_allocations.load();
  probe = new std::vector<int>(16);
  delete probe;
  ASSERT_GE(g_allocations.load() - probe_before, 2);
  const long before = g_allocations.load();
  double sum = 0.0;
  for (int i = 1; i < 2000; ++i) {
    for (auto& r : readers) {
      sum += r->read(0.01 * i).state_of_charge;
      r->on_frame_processed(0.01 * i, 0.01);
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace slamadapt
