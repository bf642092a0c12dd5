#include "slamadapt/base/parse_number.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace slamadapt {
namespace {

// Decimal syntax only: from_chars would also take "nan", "inf" and hex digits after "0x" is
// refused anyway; the explicit check keeps the accepted language obvious.
bool decimal_syntax(std::string_view t) {
  std::size_t i = 0;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i, ++digits;
  if (i < t.size() && t[i] == '.') {
    ++i;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == t.size();
}

[[noreturn]] void refuse(std::string_view text, std::string_view what, const NumberRule& rule) {
  std::string message(what);
  message.append(" '").append(text).append("': expected ").append(rule.describe());
  throw std::invalid_argument(message);
}

}  // namespace

std::string NumberRule::describe() const {
  const std::string kind = integer ? "an integer" : "a number";
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  if (has_min && has_max) {
    std::string s = kind;
    s.append(" in ").append(min_open ? "(" : "[").append(format_number(min)).append(", ");
    s.append(format_number(max)).append(max_open ? ")" : "]");
    return s;
  }
  if (has_min) return kind + (min_open ? " > " : " >= ") + format_number(min);
  if (has_max) return kind + (max_open ? " < " : " <= ") + format_number(max);
  return kind;
}

bool NumberRule::admits(double value) const {
  if (!std::isfinite(value)) return false;
  if (integer && value != std::floor(value)) return false;
  if (min_open ? !(value > min) : !(value >= min)) return false;
  if (max_open ? !(value < max) : !(value <= max)) return false;
  return true;
}

std::optional<double> to_number(std::string_view text) {
  if (!decimal_syntax(text)) return std::nullopt;
  std::string_view digits = text;
  if (digits.front() == '+') digits.remove_prefix(1);  // from_chars refuses a leading '+'
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec != std::errc() || ptr != digits.data() + digits.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

double parse_number(std::string_view text, std::string_view what, const NumberRule& rule) {
  const std::optional<double> value = to_number(text);
  if (!value || !rule.admits(*value)) refuse(text, what, rule);
  return *value;
}

double parse_duration_s(std::string_view text, std::string_view what) {
  double unit = 1.0;
  std::string_view number = text;
  if (!number.empty()) {
    const char last = number.back();
    if (last == 's' || last == 'm' || last == 'h') {
      unit = last == 'h' ? 3600.0 : last == 'm' ? 60.0 : 1.0;
      number.remove_suffix(1);
    }
  }
  const std::optional<double> value = to_number(number);
  if (!value || !(*value >= 0.0) || !std::isfinite(*value * unit)) {
    throw std::invalid_argument(std::string(what) + " '" + std::string(text) +
                                "': expected a duration >= 0: seconds, or a number then s, m or h "
                                "(90, 90s, 30m, 1.5h)");
  }
  return *value * unit;
}

std::int64_t parse_integer(std::string_view text, std::string_view what, NumberRule rule) {
  rule.integer = true;
  std::string_view digits = text;
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec != std::errc() || ptr != digits.data() + digits.size() || digits.empty() ||
      !rule.admits(double(value))) {
    refuse(text, what, rule);
  }
  return value;
}

std::string format_number(double value) {
  char buffer[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

}  // namespace slamadapt
