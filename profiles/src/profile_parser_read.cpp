// The YAML reading helpers of the profile parser: mappings read pair by pair (duplicate and
// unknown keys reported), required keys, strings, and numbers with their range rules.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "profile_parser.hpp"
#include "profile_yaml.hpp"

namespace slamadapt::profiles::detail {

std::string ProfileParser::join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

// Reads the pairs of a mapping into `fields`, reporting non-string keys, duplicates and keys not
// in `allowed` (unless `allowed` is empty: any key). Returns false when `node` is not a mapping.
bool ProfileParser::read_map(const YAML::Node& node, const std::string& path,
                             const std::vector<std::string>& allowed,
                             std::vector<std::pair<std::string, YAML::Node>>& fields,
                             Severity unknown_severity) {
  if (!node.IsMap()) {
    error(node, path, std::string("expected a mapping, got ") + kind_name(node));
    return false;
  }
  std::set<std::string> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    const YAML::Node value = it->second;
    if (!key.IsScalar()) {
      error(key, path, std::string("a key must be a plain string, got ") + kind_name(key));
      continue;
    }
    const std::string name = key.Scalar();
    const std::string key_path = join(path, name);
    if (!seen.insert(name).second) {
      error(key, key_path, "duplicate key '" + name + "'");
      continue;
    }
    if (!allowed.empty() &&
        std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      std::string known;
      for (const auto& a : allowed) known += (known.empty() ? "" : ", ") + a;
      add(unknown_severity, key.Mark(), key_path, "unknown key '" + name + "' (known: " + known + ")");
      if (unknown_severity == Severity::kError) continue;
    }
    fields.emplace_back(name, value);
  }
  return true;
}

const YAML::Node* ProfileParser::field(
    const std::vector<std::pair<std::string, YAML::Node>>& fields, const std::string& name) {
  for (const auto& [k, v] : fields) {
    if (k == name) return &v;
  }
  return nullptr;
}

const YAML::Node* ProfileParser::require(
    const std::vector<std::pair<std::string, YAML::Node>>& fields,
    const YAML::Node& parent,
    const std::string& path,
    const std::string& name) {
  const YAML::Node* f = field(fields, name);
  if (f == nullptr) error(parent, join(path, name), "missing required key '" + name + "'");
  return f;
}

bool ProfileParser::read_string(const YAML::Node& node, const std::string& path, std::string& out,
                                bool allow_empty) {
  if (!node.IsScalar()) {
    error(node, path, std::string("expected a string, got ") + kind_name(node));
    return false;
  }
  out = node.Scalar();
  if (!allow_empty && out.empty()) {
    error(node, path, "must not be empty");
    return false;
  }
  return true;
}

// A number (integer or real literal); `rule` checks the range and returns "" or what it requires.
bool ProfileParser::read_number(const YAML::Node& node, const std::string& path, double& out,
                                const std::function<const char*(double)>& rule) {
  if (!node.IsScalar()) {
    error(node, path, std::string("expected a number, got ") + kind_name(node));
    return false;
  }
  const Scalar s = classify(node);
  if (s.kind != Scalar::Kind::kInt && s.kind != Scalar::Kind::kReal) {
    error(node, path, std::string("expected a number, got ") + kind_name(node) + " '" + s.text + "'");
    return false;
  }
  if (const char* broken = rule(s.r); broken != nullptr && *broken != '\0') {
    error(node, path, "value " + s.text + " out of range: " + broken);
    return false;
  }
  out = s.r;
  return true;
}

const char* ProfileParser::non_negative(double v) {
  return std::isfinite(v) && v >= 0.0 ? "" : "must be finite and >= 0";
}

const char* ProfileParser::positive(double v) {
  return std::isfinite(v) && v > 0.0 ? "" : "must be finite and > 0";
}

const char* ProfileParser::finite(double v) { return std::isfinite(v) ? "" : "must be finite"; }

const char* ProfileParser::unit_interval(double v) {
  return v > 0.0 && v <= 1.0 ? "" : "must be in (0, 1]";
}

}  // namespace slamadapt::profiles::detail
