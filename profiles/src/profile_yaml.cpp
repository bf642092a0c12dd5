#include "profile_yaml.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

namespace slamadapt::profiles::detail {

bool parse_real_text(std::string_view t, double& out) {
  if (t == ".inf" || t == ".Inf" || t == ".INF" || t == "+.inf" || t == "+.Inf" || t == "+.INF") {
    out = std::numeric_limits<double>::infinity();
    return true;
  }
  if (t == "-.inf" || t == "-.Inf" || t == "-.INF") {
    out = -std::numeric_limits<double>::infinity();
    return true;
  }
  if (t == ".nan" || t == ".NaN" || t == ".NAN") {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  // YAML core floats: [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)? ; from_chars is more
  // lenient (accepts "inf", "nan", hex), so check the characters first.
  for (char c : t) {
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '-' || c == '+')) {
      return false;
    }
  }
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && ptr == t.data() + t.size();
}

bool parse_int_text(std::string_view t, std::int64_t& out) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  std::size_t start = t.front() == '-' ? 1 : 0;
  if (start == t.size()) return false;
  for (std::size_t k = start; k < t.size(); ++k) {
    if (t[k] < '0' || t[k] > '9') return false;
  }
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && ptr == t.data() + t.size();
}

Scalar classify(const YAML::Node& node) {
  Scalar s;
  s.text = node.Scalar();
  if (node.Tag() == "!") return s;  // quoted: always a string
  const std::string& t = s.text;
  if (t.empty() || t == "~" || t == "null" || t == "Null" || t == "NULL") {
    s.kind = Scalar::Kind::kNull;
  } else if (t == "true" || t == "True" || t == "TRUE") {
    s.kind = Scalar::Kind::kBool;
    s.b = true;
  } else if (t == "false" || t == "False" || t == "FALSE") {
    s.kind = Scalar::Kind::kBool;
    s.b = false;
  } else if (parse_int_text(t, s.i)) {
    s.kind = Scalar::Kind::kInt;
    s.r = static_cast<double>(s.i);
  } else if (parse_real_text(t, s.r)) {
    s.kind = Scalar::Kind::kReal;
  }
  return s;
}

const char* kind_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined: return "nothing";
    case YAML::NodeType::Null: return "null";
    case YAML::NodeType::Scalar: break;
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
  }
  switch (classify(node).kind) {
    case Scalar::Kind::kNull: return "null";
    case Scalar::Kind::kBool: return "a boolean";
    case Scalar::Kind::kInt: return "an integer";
    case Scalar::Kind::kReal: return "a real number";
    case Scalar::Kind::kString: return "a string";
  }
  return "a scalar";
}

std::string format_double(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  std::string text(buffer, ec == std::errc() ? ptr : buffer);
  if (text.find_first_of(".eE") == std::string::npos) text += ".0";
  return text;
}

// Offset of the first byte that does not start or continue a valid UTF-8 sequence (overlong forms,
// surrogates and code points above U+10FFFF are invalid), or nullopt.
std::optional<std::size_t> first_invalid_utf8(std::string_view text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = s[i];
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4;
      cp = c & 0x07;
    } else {
      return i;
    }
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (s[i + k] & 0x3F);
    }
    const bool overlong = (len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000);
    if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += len;
  }
  return std::nullopt;
}

}  // namespace slamadapt::profiles::detail
