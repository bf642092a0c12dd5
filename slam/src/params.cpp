#include "slamadapt/slam/params.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace slamadapt::slam {
namespace {

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

std::string type_name_of(const ParamValue& value) {
  switch (value.index()) {
    case 0: return "bool";
    case 1: return "integer";
    case 2: return "real";
    default: return "string";
  }
}

std::string with_context(std::string_view context, const std::string& text) {
  if (context.empty()) return text;
  return std::string(context) + ": " + text;
}

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return std::string(text.substr(first, last - first + 1));
}

}  // namespace

const ParamDescription* find_param(const std::vector<ParamDescription>& descriptions,
                                   std::string_view name) {
  for (const auto& d : descriptions) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

ParamSet default_params(const std::vector<ParamDescription>& descriptions) {
  ParamSet set;
  for (const auto& d : descriptions) set[d.name] = d.default_value;
  return set;
}

std::string describe_range(const ParamDescription& d) {
  std::string unit;
  if (!d.unit.empty()) {
    unit = " ";
    unit += d.unit;
  }
  switch (d.type) {
    case ParamType::kBool:
      return "true|false";
    case ParamType::kChoice:
    case ParamType::kInt:
      if (d.type == ParamType::kChoice || !d.choices.empty()) {
        std::string out = "one of {";
        for (size_t i = 0; i < d.choices.size(); ++i) {
          if (i > 0) out += ", ";
          out += d.choices[i];
        }
        out += "}";
        out += unit;
        return out;
      }
      {
        std::string out = "integer in [";
        out += format_number(d.min);
        out += ", ";
        out += format_number(d.max);
        out += "]";
        out += unit;
        return out;
      }
    case ParamType::kReal:
    {
      std::string out = "[";
      out += format_number(d.min);
      out += ", ";
      out += format_number(d.max);
      out += "]";
      out += unit;
      return out;
    }
  }
  return {};
}

std::string check_param(const ParamDescription& d, const ParamValue& value) {
  const std::string head = "parameter '" + d.name + "' = " + to_string(value) + ": ";
  const std::string rule = "must be " + describe_range(d);
  switch (d.type) {
    case ParamType::kBool:
      if (!std::holds_alternative<bool>(value)) return head + "expected a bool, got a " +
                                                        type_name_of(value);
      return {};
    case ParamType::kInt: {
      if (!std::holds_alternative<std::int64_t>(value)) {
        return head + "expected an integer, got a " + type_name_of(value) + " (" + rule + ")";
      }
      const auto v = std::get<std::int64_t>(value);
      if (!d.choices.empty()) {
        const std::string text = std::to_string(v);
        if (std::find(d.choices.begin(), d.choices.end(), text) == d.choices.end()) {
          return head + rule;
        }
        return {};
      }
      if (double(v) < d.min || double(v) > d.max) return head + rule;
      return {};
    }
    case ParamType::kReal: {
      double v = 0.0;
      if (std::holds_alternative<double>(value)) {
        v = std::get<double>(value);
      } else if (std::holds_alternative<std::int64_t>(value)) {
        v = double(std::get<std::int64_t>(value));
      } else {
        return head + "expected a real, got a " + type_name_of(value) + " (" + rule + ")";
      }
      if (!std::isfinite(v) || v < d.min || v > d.max) return head + rule;
      return {};
    }
    case ParamType::kChoice: {
      if (!std::holds_alternative<std::string>(value)) {
        return head + "expected a string, got a " + type_name_of(value) + " (" + rule + ")";
      }
      const auto& s = std::get<std::string>(value);
      if (std::find(d.choices.begin(), d.choices.end(), s) == d.choices.end()) return head + rule;
      return {};
    }
  }
  return {};
}

void validate_params(const std::vector<ParamDescription>& descriptions, const ParamSet& params,
                     std::string_view context) {
  std::string problems;
  for (const auto& [name, value] : params) {
    const ParamDescription* d = find_param(descriptions, name);
    std::string problem;
    if (d == nullptr) {
      problem = "unknown parameter '" + name + "' (known:";
      for (const auto& k : descriptions) problem += " " + k.name;
      problem += ")";
    } else {
      problem = check_param(*d, value);
    }
    if (problem.empty()) continue;
    if (!problems.empty()) problems += '\n';
    problems += with_context(context, problem);
  }
  if (!problems.empty()) throw ParamError(problems);
}

ParamSet merge_params(const std::vector<ParamDescription>& descriptions, const ParamSet& base,
                      const ParamSet& update, std::string_view context) {
  validate_params(descriptions, update, context);
  ParamSet merged = base;
  for (const auto& [name, value] : update) {
    const ParamDescription* d = find_param(descriptions, name);
    if (d->type == ParamType::kReal && std::holds_alternative<std::int64_t>(value)) {
      merged[name] = double(std::get<std::int64_t>(value));
    } else {
      merged[name] = value;
    }
  }
  return merged;
}

ParamValue parse_param_value(const ParamDescription& d, std::string_view raw) {
  const std::string text = trim(raw);
  const auto fail = [&](const std::string& why) -> ParamError {
    return ParamError("parameter '" + d.name + "': cannot read '" + text + "' as " + why +
                      " (must be " + describe_range(d) + ")");
  };
  ParamValue value;
  switch (d.type) {
    case ParamType::kBool:
      if (text == "true" || text == "1" || text == "on" || text == "yes") {
        value = true;
      } else if (text == "false" || text == "0" || text == "off" || text == "no") {
        value = false;
      } else {
        throw fail("a bool");
      }
      break;
    case ParamType::kInt: {
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
        throw fail("an integer");
      }
      value = v;
      break;
    }
    case ParamType::kReal: {
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
        throw fail("a real");
      }
      value = v;
      break;
    }
    case ParamType::kChoice:
      value = text;
      break;
  }
  if (auto problem = check_param(d, value); !problem.empty()) throw ParamError(problem);
  return value;
}

std::pair<std::string, ParamValue> parse_param_assignment(
    const std::vector<ParamDescription>& descriptions, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    throw ParamError("parameter assignment '" + std::string(assignment) +
                     "': expected name=value");
  }
  const std::string name = trim(assignment.substr(0, eq));
  const ParamDescription* d = find_param(descriptions, name);
  if (d == nullptr) {
    std::string known;
    for (const auto& k : descriptions) known += " " + k.name;
    throw ParamError("unknown parameter '" + name + "' (known:" + known + ")");
  }
  return {name, parse_param_value(*d, assignment.substr(eq + 1))};
}

std::string to_string(const ParamValue& value) {
  switch (value.index()) {
    case 0: return std::get<bool>(value) ? "true" : "false";
    case 1: return std::to_string(std::get<std::int64_t>(value));
    case 2: return format_number(std::get<double>(value));
    default: return std::get<std::string>(value);
  }
}

std::string to_string(ParamType type) {
  switch (type) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kReal: return "real";
    case ParamType::kChoice: return "choice";
  }
  return "?";
}

std::string to_string(ApplyMode mode) {
  switch (mode) {
    case ApplyMode::kLive: return "live";
    case ApplyMode::kResample: return "resample";
    case ApplyMode::kReinit: return "reinit";
  }
  return "?";
}

std::string format_params(const ParamSet& params) {
  std::string out;
  for (const auto& [name, value] : params) {
    if (!out.empty()) out += ", ";
    out += name;
    out += '=';
    out += to_string(value);
  }
  return out;
}

namespace {
const ParamValue& lookup(const ParamSet& params, const std::string& name) {
  const auto it = params.find(name);
  if (it == params.end()) throw ParamError("parameter '" + name + "' is not set");
  return it->second;
}
}  // namespace

bool get_bool(const ParamSet& params, const std::string& name) {
  const auto& v = lookup(params, name);
  if (!std::holds_alternative<bool>(v)) throw ParamError("parameter '" + name + "' is not a bool");
  return std::get<bool>(v);
}

std::int64_t get_int(const ParamSet& params, const std::string& name) {
  const auto& v = lookup(params, name);
  if (!std::holds_alternative<std::int64_t>(v)) {
    throw ParamError("parameter '" + name + "' is not an integer");
  }
  return std::get<std::int64_t>(v);
}

double get_real(const ParamSet& params, const std::string& name) {
  const auto& v = lookup(params, name);
  if (std::holds_alternative<double>(v)) return std::get<double>(v);
  if (std::holds_alternative<std::int64_t>(v)) return double(std::get<std::int64_t>(v));
  throw ParamError("parameter '" + name + "' is not a real");
}

std::string get_choice(const ParamSet& params, const std::string& name) {
  const auto& v = lookup(params, name);
  if (!std::holds_alternative<std::string>(v)) {
    throw ParamError("parameter '" + name + "' is not a string");
  }
  return std::get<std::string>(v);
}

}  // namespace slamadapt::slam
