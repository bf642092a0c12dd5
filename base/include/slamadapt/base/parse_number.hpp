// One strict number parser for every option, source key and spec that a user types.
//
// A number is the whole text in decimal (optional sign, digits, optional fraction and exponent):
// "0.1abc", "2x", " 3", "", "nan" and "inf" are refused, and so is a value outside the rule's range.
// The error names what was being read (an option "--kappa", a source key "fx", a spec "gate
// 'fixed:2x'") and what was expected, e.g. `--kappa '-1': expected a number > 0`.
// The command line (runtime/cli/number_option.hpp), the source strings (runtime/sources) and the
// gate specs (runtime/core/gate_spec.cpp) all read their numbers with these functions.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

namespace slamadapt {

/// What a number must be: its range (each end open or closed) and whether it is an integer.
struct NumberRule {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;  ///< true: value > min; false: value >= min
  bool max_open = false;  ///< true: value < max; false: value <= max
  bool integer = false;

  /// Any finite number.
  static NumberRule any() { return {}; }
  /// A number > 0.
  static NumberRule positive() { return {0.0, std::numeric_limits<double>::infinity(), true}; }
  /// A number >= 0.
  static NumberRule non_negative() { return {0.0}; }
  /// A number in [lo, hi].
  static NumberRule in(double lo, double hi) { return {lo, hi}; }
  /// An integer >= lo.
  static NumberRule integer_from(double lo) {
    return {lo, std::numeric_limits<double>::infinity(), false, false, true};
  }
  /// An integer in [lo, hi].
  static NumberRule integer_in(double lo, double hi) { return {lo, hi, false, false, true}; }

  /// "a number > 0", "an integer >= 1", "a number in [0, 1]", ...
  [[nodiscard]] std::string describe() const;
  /// True when `value` (finite) obeys the rule.
  [[nodiscard]] bool admits(double value) const;
};

/// The whole of `text` as a finite decimal number; nullopt when it is not one.
[[nodiscard]] std::optional<double> to_number(std::string_view text);

/// Parses `text` under `rule`; throws std::invalid_argument
/// "<what> '<text>': expected <rule.describe()>" when it is no number or out of range.
[[nodiscard]] double parse_number(std::string_view text,
                                  std::string_view what,
                                  const NumberRule& rule = NumberRule::any());

/// parse_number for integers (`rule.integer` is implied); the value fits an int64.
[[nodiscard]] std::int64_t parse_integer(std::string_view text,
                                         std::string_view what,
                                         NumberRule rule = NumberRule::integer_from(
                                             double(std::numeric_limits<std::int64_t>::min())));

/// A duration in seconds from "90", "90s", "30m" or "1.5h" (a number >= 0, then s, m or h;
/// no unit: seconds). Throws std::invalid_argument naming `what`, e.g. "--time-budget '3x'".
[[nodiscard]] double parse_duration_s(std::string_view text, std::string_view what);

/// Shortest text that parse_number reads back as `value` ("0.5", "30", "1e-06").
[[nodiscard]] std::string format_number(double value);

}  // namespace slamadapt
