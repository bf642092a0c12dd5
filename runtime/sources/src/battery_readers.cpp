// Fixed, scripted and simulated battery readers, and the command-line spec parser.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "slamadapt/base/input_file.hpp"
#include "slamadapt/base/parse_number.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"

namespace slamadapt::runtime {

double BatteryReader::energy_used_j() const { return std::numeric_limits<double>::quiet_NaN(); }

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view text, double& out) {
  const std::optional<double> value = to_number(trim(text));
  if (value) out = *value;
  return value.has_value();
}

class FixedBattery final : public BatteryReader {
 public:
  explicit FixedBattery(double level) : level_(level) {}
  BatteryReading read(double /*t_s*/) override { return {level_, BatteryStatus::kOk, ""}; }
  std::string describe() const override {
    std::ostringstream out;
    out << "fixed:" << level_;
    return out.str();
  }

 private:
  double level_;
};

class ScriptedBattery final : public BatteryReader {
 public:
  ScriptedBattery(std::string path, std::vector<double> t_s, std::vector<double> level)
      : path_(std::move(path)), t_s_(std::move(t_s)), level_(std::move(level)) {}

  BatteryReading read(double t_s) override {
    if (std::isnan(t_s)) return {level_.front(), BatteryStatus::kOk, ""};
    if (t_s <= t_s_.front()) return {level_.front(), BatteryStatus::kOk, ""};
    if (t_s >= t_s_.back()) return {level_.back(), BatteryStatus::kOk, ""};
    const auto it = std::upper_bound(t_s_.begin(), t_s_.end(), t_s);
    const std::size_t hi = static_cast<std::size_t>(it - t_s_.begin());
    const std::size_t lo = hi - 1;
    // Rows far apart (e.g. -1e308 and 1e308) overflow the difference: halve both sides then.
    const double span = t_s_[hi] - t_s_[lo];
    const double w = std::isfinite(span)
                         ? (t_s - t_s_[lo]) / span
                         : (0.5 * t_s - 0.5 * t_s_[lo]) / (0.5 * t_s_[hi] - 0.5 * t_s_[lo]);
    return {level_[lo] + w * (level_[hi] - level_[lo]), BatteryStatus::kOk, ""};
  }
  std::string describe() const override {
    return "script:" + path_ + " (" + std::to_string(t_s_.size()) + " points)";
  }

 private:
  std::string path_;
  std::vector<double> t_s_;
  std::vector<double> level_;
};

class SimulatedBatteryReader final : public BatteryReader {
 public:
  explicit SimulatedBatteryReader(const policies::SimulatedBatteryOptions& options)
      : battery_(options) {}

  BatteryReading read(double t_s) override {
    battery_.advance_to(t_s);
    return {battery_.state_of_charge(), BatteryStatus::kOk, ""};
  }
  void on_frame_processed(double t_s, double energy_j) override {
    battery_.advance_to(t_s);
    battery_.consume_frame(energy_j);
  }
  std::string describe() const override {
    const auto& o = battery_.options();
    std::ostringstream out;
    out << "sim:capacity_j=" << o.capacity_j << ",initial=" << o.initial_state_of_charge
        << ",idle_w=" << o.idle_power_w << ",processing_w=" << o.processing_power_w;
    return out.str();
  }
  double energy_used_j() const override { return battery_.energy_used_j(); }

 private:
  policies::SimulatedBattery battery_;
};

}  // namespace

std::unique_ptr<BatteryReader> make_fixed_battery(double state_of_charge) {
  if (!(state_of_charge >= 0.0 && state_of_charge <= 1.0)) {
    std::ostringstream out;
    out << "fixed battery level " << state_of_charge << ": must be in [0, 1]";
    throw std::invalid_argument(out.str());
  }
  return std::make_unique<FixedBattery>(state_of_charge);
}

std::unique_ptr<BatteryReader> make_scripted_battery(const std::string& csv_path) {
  std::string text;
  if (const std::string why = read_input_file(csv_path, kMaxTextFileBytes, text); !why.empty()) {
    throw std::runtime_error(csv_path + ": cannot open battery script: it " + why);
  }
  std::istringstream in(std::move(text));
  std::vector<double> times;
  std::vector<double> levels;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view row = trim(line);
    if (row.empty() || row.front() == '#') continue;
    const auto comma = row.find(',');
    double t = 0.0;
    double b = 0.0;
    const bool numeric = comma != std::string_view::npos &&
                         parse_double(row.substr(0, comma), t) &&
                         parse_double(row.substr(comma + 1), b);
    if (!header_seen) {
      header_seen = true;
      if (!numeric) continue;  // the header line
    }
    auto fail = [&](const std::string& rule) {
      throw std::runtime_error(csv_path + ":" + std::to_string(line_no) + ": " + rule + " (got '" +
                               std::string(row) + "')");
    };
    if (!numeric) fail("expected 't_s,state_of_charge' with two numbers");
    if (!std::isfinite(t)) fail("t_s must be finite");
    if (!(b >= 0.0 && b <= 1.0)) fail("state_of_charge must be in [0, 1]");
    if (!times.empty() && !(t > times.back())) fail("t_s must be strictly increasing");
    times.push_back(t);
    levels.push_back(b);
  }
  if (times.empty()) throw std::runtime_error(csv_path + ": battery script has no data rows");
  return std::make_unique<ScriptedBattery>(csv_path, std::move(times), std::move(levels));
}

std::unique_ptr<BatteryReader> make_simulated_battery(
    const policies::SimulatedBatteryOptions& options) {
  return std::make_unique<SimulatedBatteryReader>(options);
}

policies::SimulatedBatteryOptions parse_simulated_battery(const std::string& spec) {
  if (spec.rfind("sim", 0) != 0 || (spec.size() > 3 && spec[3] != ':')) {
    throw std::invalid_argument("battery '" + spec + "': not a sim[:key=value,...] spec");
  }
  const std::string arg = spec.size() > 4 ? spec.substr(4) : std::string();
  policies::SimulatedBatteryOptions options;
  std::string_view rest = arg;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    const auto eq = item.find('=');
    double value = 0.0;
    if (eq == std::string_view::npos || !parse_double(item.substr(eq + 1), value)) {
      throw std::invalid_argument("battery '" + spec + "': '" + std::string(item) +
                                  "' is not key=number");
    }
    const std::string_view key = trim(item.substr(0, eq));
    if (key == "capacity_j") {
      options.capacity_j = value;
    } else if (key == "initial") {
      options.initial_state_of_charge = value;
    } else if (key == "idle_w") {
      options.idle_power_w = value;
    } else if (key == "processing_w") {
      options.processing_power_w = value;
    } else {
      throw std::invalid_argument("battery '" + spec + "': unknown key '" + std::string(key) +
                                  "' (known: capacity_j, initial, idle_w, processing_w)");
    }
  }
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("battery '" + spec + "': " + e.what());
  }
  return options;
}

std::string to_string(const policies::SimulatedBatteryOptions& options) {
  return "sim:capacity_j=" + format_number(options.capacity_j) +
         ",initial=" + format_number(options.initial_state_of_charge) +
         ",idle_w=" + format_number(options.idle_power_w) +
         ",processing_w=" + format_number(options.processing_power_w);
}

std::unique_ptr<BatteryReader> make_battery_reader(const std::string& spec) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string arg = colon == std::string::npos ? std::string() : spec.substr(colon + 1);
  const std::string usage =
      " (expected sim[:key=value,...], fixed:<level>, sysfs[:<folder>] or script:<file.csv>)";
  if (kind == "fixed") {
    double level = 0.0;
    if (!parse_double(arg, level)) {
      throw std::invalid_argument("battery '" + spec + "': fixed needs a level in [0, 1]" + usage);
    }
    return make_fixed_battery(level);
  }
  if (kind == "sysfs") {
    SysfsBatteryOptions options;
    options.path = arg;
    return make_sysfs_battery(options);
  }
  if (kind == "script") {
    if (arg.empty()) throw std::invalid_argument("battery '" + spec + "': script needs a file" + usage);
    return make_scripted_battery(arg);
  }
  if (kind == "sim") return make_simulated_battery(parse_simulated_battery(spec));
  throw std::invalid_argument("battery '" + spec + "': unknown kind '" + kind + "'" + usage);
}

}  // namespace slamadapt::runtime
