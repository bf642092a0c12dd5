// Linux sysfs power_supply battery reader.
//
// Files (Documentation/ABI/testing/sysfs-class-power): `capacity` is the charge in percent;
// `energy_now`/`energy_full` are in µWh and `charge_now`/`charge_full` in µAh (either ratio is the
// state of charge). They are read with POSIX open/read into a stack buffer, at most once per
// poll period, so read() does not allocate.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "slamadapt/runtime/sources/battery_reader.hpp"

namespace slamadapt::runtime {
namespace {

// Reads a small text file holding one number. False on any failure (missing, empty, not a number).
bool read_number(const std::string& path, double& out) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  char buffer[64];
  const ssize_t n = ::read(fd, buffer, sizeof(buffer) - 1);
  ::close(fd);
  if (n <= 0) return false;
  const char* begin = buffer;
  const char* end = buffer + n;
  while (begin < end && (*begin == ' ' || *begin == '\t')) ++begin;
  while (end > begin && (end[-1] == '\n' || end[-1] == '\r' || end[-1] == ' ')) --end;
  if (begin == end) return false;
  const auto [ptr, ec] = std::from_chars(begin, end, out);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

enum class Mode { kCapacity, kEnergy, kCharge };

class SysfsBattery final : public BatteryReader {
 public:
  SysfsBattery(const SysfsBatteryOptions& options, std::string folder, Mode mode)
      : options_(options), folder_(std::move(folder)), mode_(mode) {
    switch (mode_) {
      case Mode::kCapacity: now_path_ = folder_ + "/capacity"; break;
      case Mode::kEnergy:
        now_path_ = folder_ + "/energy_now";
        full_path_ = folder_ + "/energy_full";
        break;
      case Mode::kCharge:
        now_path_ = folder_ + "/charge_now";
        full_path_ = folder_ + "/charge_full";
        break;
    }
  }

  BatteryReading read(double t_s) override {
    const bool due = !polled_ || t_s < last_poll_t_s_ || t_s - last_poll_t_s_ >= options_.poll_period_s;
    if (due) poll(t_s);
    if (!has_valid_) return {kFallbackStateOfCharge, BatteryStatus::kFallback, "no valid reading"};
    if (t_s - last_valid_t_s_ > options_.stale_after_s) {
      return {kFallbackStateOfCharge, BatteryStatus::kFallback, "stale reading"};
    }
    return {level_, BatteryStatus::kOk, ""};
  }

  std::string describe() const override {
    const char* what = mode_ == Mode::kCapacity ? "capacity"
                       : mode_ == Mode::kEnergy ? "energy_now/energy_full"
                                                : "charge_now/charge_full";
    return "sysfs:" + folder_ + " (" + what + ")";
  }
  std::string last_error() const override { return last_error_; }

 private:
  void poll(double t_s) {
    polled_ = true;
    last_poll_t_s_ = t_s;
    double level = 0.0;
    bool ok = false;
    double now = 0.0;
    double full = 0.0;
    if (mode_ == Mode::kCapacity) {
      ok = read_number(now_path_, now) && now >= 0.0 && now <= 100.0;
      level = now / 100.0;
    } else {
      ok = read_number(now_path_, now) && read_number(full_path_, full) && now >= 0.0 && full > 0.0;
      level = ok ? std::min(1.0, now / full) : 0.0;  // a worn pack can report now > full briefly
    }
    if (ok) {
      level_ = level;
      has_valid_ = true;
      last_valid_t_s_ = t_s;
      failing_ = false;
      return;
    }
    if (!failing_) {  // allocate the message only when a failure starts
      failing_ = true;
      last_error_ = describe() + ": unreadable or out-of-range value in " + now_path_ +
                    (full_path_.empty() ? std::string() : " / " + full_path_);
    }
  }

  SysfsBatteryOptions options_;
  std::string folder_;
  Mode mode_;
  std::string now_path_;
  std::string full_path_;
  bool polled_ = false;
  double last_poll_t_s_ = 0.0;
  bool has_valid_ = false;
  double last_valid_t_s_ = 0.0;
  double level_ = kFallbackStateOfCharge;
  bool failing_ = false;
  std::string last_error_;
};

std::string find_battery_folder() {
  const std::filesystem::path root = "/sys/class/power_supply";
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(root, ec)) {
    std::ifstream type_file(entry.path() / "type");
    std::string type;
    if (type_file >> type && type == "Battery") return entry.path().string();
  }
  return {};
}

}  // namespace

void SysfsBatteryOptions::validate() const {
  std::ostringstream out;
  if (!(std::isfinite(poll_period_s) && poll_period_s > 0.0)) {
    out << "SysfsBatteryOptions.poll_period_s = " << poll_period_s << ": must be finite and > 0\n";
  }
  if (!(std::isfinite(stale_after_s) && stale_after_s > poll_period_s)) {
    out << "SysfsBatteryOptions.stale_after_s = " << stale_after_s
        << ": must be finite and > poll_period_s\n";
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  if (!text.empty()) throw std::invalid_argument(text);
}

std::unique_ptr<BatteryReader> make_sysfs_battery(const SysfsBatteryOptions& options) {
  options.validate();
  std::string folder = options.path;
  if (folder.empty()) {
    folder = find_battery_folder();
    if (folder.empty()) {
      throw std::runtime_error(
          "sysfs battery: no power_supply of type Battery under /sys/class/power_supply "
          "(use --battery sim, fixed:<level> or script:<file.csv>)");
    }
  }
  double value = 0.0;
  Mode mode;
  if (read_number(folder + "/capacity", value)) {
    mode = Mode::kCapacity;
  } else if (read_number(folder + "/energy_now", value) &&
             read_number(folder + "/energy_full", value)) {
    mode = Mode::kEnergy;
  } else if (read_number(folder + "/charge_now", value) &&
             read_number(folder + "/charge_full", value)) {
    mode = Mode::kCharge;
  } else {
    throw std::runtime_error("sysfs battery " + folder +
                             ": none of capacity, energy_now+energy_full, charge_now+charge_full "
                             "is readable as a number");
  }
  return std::make_unique<SysfsBattery>(options, folder, mode);
}

}  // namespace slamadapt::runtime
