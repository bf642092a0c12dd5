#include "slamadapt/runtime/sources/energy_meter.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <system_error>

namespace slamadapt::runtime {

namespace {

namespace fs = std::filesystem;

/// The unsigned integer a sysfs file holds (trailing whitespace allowed); nullopt with `why` set
/// when the file cannot be opened or read, or holds something else.
std::optional<std::uint64_t> read_counter(const std::string& path, std::string& why) {
  std::ifstream in(path);
  if (!in) {
    why = path + ": cannot open (" + std::error_code(errno, std::generic_category()).message() + ")";
    return std::nullopt;
  }
  std::string text;
  std::getline(in, text);
  if (in.bad() || (in.fail() && !in.eof())) {
    why = path + ": cannot read";
    return std::nullopt;
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == '\n' || text.back() == '\r' ||
                           text.back() == '\t')) {
    text.pop_back();
  }
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
    why = path + ": '" + text + "' is not a counter (expected an unsigned integer, µJ)";
    return std::nullopt;
  }
  return v;
}

}  // namespace

std::unique_ptr<RaplEnergyMeter> RaplEnergyMeter::open(const std::string& powercap_root,
                                                       std::string* why_not) {
  std::string why;
  auto fail = [&](std::string reason) -> std::unique_ptr<RaplEnergyMeter> {
    if (why_not) *why_not = std::move(reason);
    return nullptr;
  };
  std::error_code ec;
  if (!fs::is_directory(powercap_root, ec)) {
    return fail(powercap_root + ": no such folder (no powercap driver)");
  }
  // Top-level zones only: "intel-rapl:0", not the sub-zone "intel-rapl:0:1".
  static const std::regex kZone("intel-rapl:[0-9]+");
  std::vector<std::string> dirs;
  for (const auto& e : fs::directory_iterator(powercap_root, ec)) {
    if (std::regex_match(e.path().filename().string(), kZone)) dirs.push_back(e.path().string());
  }
  if (ec) return fail(powercap_root + ": cannot list (" + ec.message() + ")");
  if (dirs.empty()) return fail(powercap_root + ": no intel-rapl:N zone");
  std::sort(dirs.begin(), dirs.end());
  std::unique_ptr<RaplEnergyMeter> meter(new RaplEnergyMeter());
  for (const auto& dir : dirs) {
    Zone z;
    z.energy_path = dir + "/energy_uj";
    const auto range = read_counter(dir + "/max_energy_range_uj", why);
    if (!range) return fail(why);
    if (*range == 0) return fail(dir + "/max_energy_range_uj: 0 (no usable counter)");
    const auto now = read_counter(z.energy_path, why);
    if (!now) return fail(why);
    if (*now > *range) {
      return fail(z.energy_path + ": " + std::to_string(*now) + " is above max_energy_range_uj " +
                  std::to_string(*range));
    }
    z.max_range_uj = *range;
    z.last_uj = *now;
    meter->zones_.push_back(z);
    meter->zone_dirs_.push_back(dir);
  }
  return meter;
}

bool RaplEnergyMeter::read_j(double& joules) {
  std::uint64_t total_uj = 0;
  for (Zone& z : zones_) {
    const auto now = read_counter(z.energy_path, error_);
    if (!now) return false;
    // The counter runs from 0 to max_range_uj and then starts at 0 again.
    const std::uint64_t advance =
        *now >= z.last_uj ? *now - z.last_uj : (z.max_range_uj - z.last_uj) + *now + 1;
    z.accumulated_uj += advance;
    z.last_uj = *now;
    total_uj += z.accumulated_uj;
  }
  error_.clear();
  joules = double(total_uj) * 1e-6;
  return true;
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

EnergyMeasurement::EnergyMeasurement(double cpu_power_w, const std::string& powercap_root)
    : cpu_power_w_(cpu_power_w), rapl_(RaplEnergyMeter::open(powercap_root, &why_modelled_)) {}

void EnergyMeasurement::start() {
  cpu_start_s_ = process_cpu_seconds();
  if (rapl_ && !rapl_->read_j(rapl_start_j_)) {
    why_modelled_ = rapl_->error();
    rapl_.reset();
  }
}

double EnergyMeasurement::joules() {
  if (rapl_) {
    double now = 0.0;
    if (rapl_->read_j(now)) return now - rapl_start_j_;
    why_modelled_ = rapl_->error();
    rapl_.reset();
  }
  return (process_cpu_seconds() - cpu_start_s_) * cpu_power_w_;
}

const char* EnergyMeasurement::source() const {
  return rapl_ ? kEnergySourceRapl : kEnergySourceModelled;
}

}  // namespace slamadapt::runtime
