// YAML scalars as the profile format reads and writes them (internal to profiles/src): typing of
// plain scalars by YAML 1.2 core schema rules, number text that reads back bit-exactly, and the
// UTF-8 check of a file's text. Shared by the parser (profile_parser.cpp) and the writer
// (profile_file.cpp) so that both follow the same rules.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace slamadapt::profiles::detail {

/// What a plain or quoted YAML scalar holds, by YAML 1.2 core schema rules (yaml-cpp leaves plain
/// scalars untyped: Tag() "?" for plain, "!" for quoted).
struct Scalar {
  enum class Kind { kNull, kBool, kInt, kReal, kString };
  Kind kind = Kind::kString;
  bool b = false;
  std::int64_t i = 0;
  double r = 0.0;
  std::string text;
};

/// A core schema float (optional sign, digits, '.', exponent; an integer literal too) or one of
/// the .inf / -.inf / .nan spellings; false for anything else.
bool parse_real_text(std::string_view t, double& out);
/// A decimal integer with optional sign that fits in int64; false for anything else.
bool parse_int_text(std::string_view t, std::int64_t& out);
/// The value of a scalar node (plain scalars typed by the core schema, quoted ones are strings).
Scalar classify(const YAML::Node& node);
/// "a mapping", "an integer", ... for messages.
const char* kind_name(const YAML::Node& node);
/// Shortest text that reads back as the same double, and as a real (".0" added to integers;
/// .nan, .inf, -.inf).
std::string format_double(double v);
/// Offset of the first byte that does not start or continue a valid UTF-8 sequence (overlong forms,
/// surrogates and code points above U+10FFFF are invalid), or nullopt.
std::optional<std::size_t> first_invalid_utf8(std::string_view text);

}  // namespace slamadapt::profiles::detail
