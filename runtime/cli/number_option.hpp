// Numeric command-line options read by the one strict parser (slamadapt/base/parse_number.hpp):
// `--kappa -1`, `--max-frames -5`, `--r-step-deg nan` and `--tau-i 0.1abc` are refused with the
// option's name and the range it takes, and --help shows each option's default.
//
//   add_number(cmd, "--kappa", args->kappa, NumberRule::positive(), "Cap: tau <= kappa * bound");
//
// The target keeps its value when the option is not given; that value is the default shown. An
// optional target shows "none" and is set only when the option is given.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "slamadapt/base/parse_number.hpp"

namespace slamadapt::cli {

/// Seconds to wait for something (a runtime, an answer, samples): > 0 and at most 10^6 s (11.6
/// days), so that every timeout converts to a clock duration without overflow ("1e300" refused).
inline const NumberRule kTimeoutRule{0.0, 1e6, true, false};

/// For text options whose empty value would silently mean something else (`--source ""` the demo,
/// `-o ""` no output): an empty value given is refused, naming the option.
inline CLI::Validator non_empty() {
  return CLI::Validator(
      [](std::string& value) {
        return value.empty() ? std::string("empty (leave the option out for its default)")
                             : std::string();
      },
      "", "non_empty");
}

namespace detail {

template <class T>
struct NumberTarget {
  using Value = T;
  static std::string shown(const T& v) { return format_number(double(v)); }
  static void set(T& target, Value v) { target = v; }
};

template <class T>
struct NumberTarget<std::optional<T>> {
  using Value = T;
  static std::string shown(const std::optional<T>& v) {
    return v ? format_number(double(*v)) : std::string("none");
  }
  static void set(std::optional<T>& target, Value v) { target = v; }
};

/// The option's first long name ("-o,--out" -> "--out"), for messages.
inline std::string long_name(const std::string& names) {
  const auto at = names.find("--");
  if (at == std::string::npos) return names;
  return names.substr(at, names.find(',', at) - at);
}

}  // namespace detail

/// Adds a numeric option `names` ("--kappa" or "-n,--max-frames") that fills `target` through
/// parse_number/parse_integer under `rule`. Integral targets imply an integer rule within the
/// type's range. The target must outlive the parse (a member of the command's shared args).
template <class Target>
CLI::Option* add_number(CLI::App* cmd,
                        const std::string& names,
                        Target& target,
                        NumberRule rule,
                        const std::string& description) {
  using Value = typename detail::NumberTarget<Target>::Value;
  static_assert(std::is_arithmetic_v<Value>, "add_number takes numbers or optional numbers");
  if constexpr (std::is_integral_v<Value>) {
    rule.integer = true;
    if (std::is_unsigned_v<Value> && rule.min < 0.0) rule.min = 0.0;
  }
  const std::string what = detail::long_name(names);
  CLI::Option* option = cmd->add_option_function<std::string>(
      names,
      [&target, rule, what](const std::string& text) {
        try {
          if constexpr (std::is_integral_v<Value>) {
            const std::int64_t v = parse_integer(text, what, rule);
            if (double(v) < double(std::numeric_limits<Value>::lowest()) ||
                double(v) > double(std::numeric_limits<Value>::max())) {
              throw std::invalid_argument(what + " '" + text + "': expected " + rule.describe() +
                                          " of at most " +
                                          std::to_string(std::numeric_limits<Value>::max()));
            }
            detail::NumberTarget<Target>::set(target, Value(v));
          } else {
            detail::NumberTarget<Target>::set(target, Value(parse_number(text, what, rule)));
          }
        } catch (const std::invalid_argument& e) {
          throw CLI::ValidationError(e.what());
        }
      },
      description);
  option->type_name(std::is_integral_v<Value> ? "INT" : "NUMBER");
  option->default_str(detail::NumberTarget<Target>::shown(target));
  return option;
}

/// Adds an option that fills `target` with `parse(text)` (a library parser beside the type's
/// to_string, returning std::nullopt for a name it does not know); an unknown name is refused as
/// "--law 'x': expected power, linear or constant" (`expected`: the names the parser takes).
template <class T, class Parse>
CLI::Option* add_choice(CLI::App* cmd, const std::string& names, std::optional<T>& target,
                        Parse parse, const char* expected, const std::string& description) {
  const std::string what = detail::long_name(names);
  CLI::Option* option = cmd->add_option_function<std::string>(
      names,
      [&target, parse, what, expected](const std::string& text) {
        const std::optional<T> v = parse(text);
        if (!v) throw CLI::ValidationError(what + " '" + text + "': expected " + expected);
        target = *v;
      },
      description);
  option->type_name("NAME");
  return option;
}

}  // namespace slamadapt::cli
