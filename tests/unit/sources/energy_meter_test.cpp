// RAPL energy counters read from a fake powercap tree (real files in a scratch folder): sums of
// top-level zones only, wrap-around, unreadable and malformed counters; the modelled fallback live.
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "slamadapt/runtime/sources/energy_meter.hpp"
#include "test_data.hpp"

namespace slamadapt {
namespace {

namespace fs = std::filesystem;
using runtime::EnergyMeasurement;
using runtime::RaplEnergyMeter;

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
}

/// A zone folder as the kernel lays it out: name, energy_uj, max_energy_range_uj.
void make_zone(const fs::path& root, const std::string& zone, std::uint64_t energy_uj,
               std::uint64_t max_uj) {
  fs::create_directories(root / zone);
  write_file(root / zone / "name", zone.find(':', 11) == std::string::npos ? "package-0\n" : "core\n");
  write_file(root / zone / "energy_uj", std::to_string(energy_uj) + "\n");
  write_file(root / zone / "max_energy_range_uj", std::to_string(max_uj) + "\n");
}

void set_energy(const fs::path& root, const std::string& zone, std::uint64_t energy_uj) {
  write_file(root / zone / "energy_uj", std::to_string(energy_uj) + "\n");
}

TEST(RaplEnergyMeter, SumsTopLevelZonesAndSkipsSubZones) {
  const fs::path root = test::scratch_dir("rapl_sum");
  make_zone(root, "intel-rapl:0", 1'000'000, 262'143'328'850);
  make_zone(root, "intel-rapl:0:0", 500'000, 262'143'328'850);  // core: part of package 0
  make_zone(root, "intel-rapl:1", 7'000'000, 262'143'328'850);
  fs::create_directories(root / "intel-rapl-mmio:0");  // another driver's zone, not summed
  std::string why;
  auto meter = RaplEnergyMeter::open(root.string(), &why);
  ASSERT_NE(meter, nullptr) << why;
  ASSERT_EQ(meter->zones().size(), 2u);
  double j = -1.0;
  ASSERT_TRUE(meter->read_j(j));
  EXPECT_DOUBLE_EQ(j, 0.0);  // nothing advanced since open
  set_energy(root, "intel-rapl:0", 3'500'000);       // +2.5 J
  set_energy(root, "intel-rapl:0:0", 400'500'000);   // a sub-zone: must not count
  set_energy(root, "intel-rapl:1", 8'000'000);       // +1 J
  ASSERT_TRUE(meter->read_j(j));
  EXPECT_NEAR(j, 3.5, 1e-9);
  set_energy(root, "intel-rapl:1", 9'250'000);  // +1.25 J more
  ASSERT_TRUE(meter->read_j(j));
  EXPECT_NEAR(j, 4.75, 1e-9);
}

TEST(RaplEnergyMeter, CountsAcrossAWrapAround) {
  const fs::path root = test::scratch_dir("rapl_wrap");
  // The counter runs 0 .. max_energy_range_uj, then 0 again.
  make_zone(root, "intel-rapl:0", 9'000'000, 9'999'999);
  auto meter = RaplEnergyMeter::open(root.string());
  ASSERT_NE(meter, nullptr);
  set_energy(root, "intel-rapl:0", 500'000);  // 9.0 -> 9.999999 (1 J - 1 µJ), wrap (+1 µJ), +0.5 J
  double j = 0.0;
  ASSERT_TRUE(meter->read_j(j));
  EXPECT_NEAR(j, 1.5, 1e-9);
  set_energy(root, "intel-rapl:0", 2'500'000);  // +2 J, no wrap
  ASSERT_TRUE(meter->read_j(j));
  EXPECT_NEAR(j, 3.5, 1e-9);
}

TEST(RaplEnergyMeter, RefusesMissingUnreadableAndMalformedCounters) {
  std::string why;
  EXPECT_EQ(RaplEnergyMeter::open("/nonexistent/powercap", &why), nullptr);
  EXPECT_NE(why.find("no such folder"), std::string::npos) << why;

  const fs::path empty = test::scratch_dir("rapl_empty");
  make_zone(empty, "intel-rapl-mmio:0", 1, 10);
  EXPECT_EQ(RaplEnergyMeter::open(empty.string(), &why), nullptr);
  EXPECT_NE(why.find("no intel-rapl:N zone"), std::string::npos) << why;

  // energy_uj that cannot be read: a folder in its place (read() fails with EISDIR even for
  // root, who ignores mode bits), and without permission when this test is not root.
  const fs::path unreadable = test::scratch_dir("rapl_unreadable");
  make_zone(unreadable, "intel-rapl:0", 1, 10);
  fs::remove(unreadable / "intel-rapl:0" / "energy_uj");
  fs::create_directories(unreadable / "intel-rapl:0" / "energy_uj");
  EXPECT_EQ(RaplEnergyMeter::open(unreadable.string(), &why), nullptr);
  EXPECT_NE(why.find("energy_uj"), std::string::npos) << why;
  if (geteuid() != 0) {
    const fs::path denied = test::scratch_dir("rapl_denied");
    make_zone(denied, "intel-rapl:0", 1, 10);
    fs::permissions(denied / "intel-rapl:0" / "energy_uj", fs::perms::none);
    EXPECT_EQ(RaplEnergyMeter::open(denied.string(), &why), nullptr);
    EXPECT_NE(why.find("cannot open"), std::string::npos) << why;
  }

  const fs::path garbage = test::scratch_dir("rapl_garbage");
  make_zone(garbage, "intel-rapl:0", 1, 10);
  write_file(garbage / "intel-rapl:0" / "energy_uj", "12abc\n");
  EXPECT_EQ(RaplEnergyMeter::open(garbage.string(), &why), nullptr);
  EXPECT_NE(why.find("'12abc' is not a counter"), std::string::npos) << why;

  const fs::path above = test::scratch_dir("rapl_above");
  make_zone(above, "intel-rapl:0", 11, 10);
  EXPECT_EQ(RaplEnergyMeter::open(above.string(), &why), nullptr);
  EXPECT_NE(why.find("above max_energy_range_uj"), std::string::npos) << why;
}

TEST(RaplEnergyMeter, ReadFailsWhenACounterBecomesUnreadable) {
  const fs::path root = test::scratch_dir("rapl_vanish");
  make_zone(root, "intel-rapl:0", 1'000'000, 262'143'328'850);
  auto meter = RaplEnergyMeter::open(root.string());
  ASSERT_NE(meter, nullptr);
  set_energy(root, "intel-rapl:0", 2'000'000);
  double j = 0.0;
  ASSERT_TRUE(meter->read_j(j));
  EXPECT_NEAR(j, 1.0, 1e-9);
  fs::remove(root / "intel-rapl:0" / "energy_uj");
  double after = 42.0;
  EXPECT_FALSE(meter->read_j(after));
  EXPECT_EQ(after, 42.0);
  EXPECT_NE(meter->error().find("energy_uj: cannot open"), std::string::npos) << meter->error();
}

TEST(EnergyMeasurement, UsesRaplWhenReadableAndFallsBackToTheModelWhenItFails) {
  const fs::path root = test::scratch_dir("rapl_measure");
  make_zone(root, "intel-rapl:0", 5'000'000, 262'143'328'850);
  EnergyMeasurement m(2.0, root.string());
  m.start();
  EXPECT_STREQ(m.source(), "rapl");
  EXPECT_TRUE(m.why_modelled().empty());
  set_energy(root, "intel-rapl:0", 7'250'000);
  EXPECT_NEAR(m.joules(), 2.25, 1e-9);
  fs::remove(root / "intel-rapl:0" / "energy_uj");
  (void)m.joules();
  EXPECT_STREQ(m.source(), "modelled");
  EXPECT_NE(m.why_modelled().find("energy_uj"), std::string::npos);
}

// This machine's own powercap, live: RAPL when the kernel exposes it readably, else the model
// (CPU seconds x watts), which must then advance with the CPU work done.
TEST(EnergyMeasurement, LiveOnThisMachine) {
  EnergyMeasurement m(2.0);
  const double c0 = runtime::process_cpu_seconds();
  m.start();
  // 0.1 s of CPU work (however loaded the machine is), at most 10 s of wall time.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  volatile double sink = 0.0;
  while (runtime::process_cpu_seconds() - c0 < 0.1 && std::chrono::steady_clock::now() < give_up) {
    sink = sink + 1.0;
  }
  const double j = m.joules();
  const double c1 = runtime::process_cpu_seconds();
  if (std::string(m.source()) == "rapl") {
    EXPECT_GT(j, 0.0);  // a package uses energy in 0.1 s of busy work
  } else {
    EXPECT_FALSE(m.why_modelled().empty());
    EXPECT_GE(j, (0.1 - 0.01) * 2.0);
    EXPECT_LE(j, (c1 - c0) * 2.0 + 1e-9);
    std::printf("modelled (RAPL: %s): %.3f J\n", m.why_modelled().c_str(), j);
  }
}

}  // namespace
}  // namespace slamadapt
