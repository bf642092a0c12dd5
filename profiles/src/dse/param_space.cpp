// Parameter-space files: parse and validate against the pipeline's parameter descriptions.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include "slamadapt/base/input_file.hpp"
#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles {

namespace {

using slam::ParamDescription;
using slam::ParamType;
using slam::ParamValue;

std::string type_name(ParamType type) {
  switch (type) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kReal: return "real";
    case ParamType::kChoice: return "choice";
  }
  return "?";
}

std::string legal_values(const ParamDescription& d) {
  std::ostringstream out;
  switch (d.type) {
    case ParamType::kBool: out << "true or false"; break;
    case ParamType::kInt:
    case ParamType::kReal: out << "[" << d.min << ", " << d.max << "]"; break;
    case ParamType::kChoice: {
      out << "one of";
      for (const std::string& c : d.choices) out << " " << c;
      break;
    }
  }
  return out.str();
}

// Collects problems as "file:line: key: message".
class Problems {
 public:
  explicit Problems(std::string file) : file_(std::move(file)) {}
  void add(const YAML::Node& at, const std::string& key, const std::string& message) {
    const int line = at.IsDefined() ? at.Mark().line + 1 : 0;
    add_line(line, key, message);
  }
  void add_line(int line, const std::string& key, const std::string& message) {
    std::ostringstream out;
    out << file_;
    if (line > 0) out << ":" << line;
    out << ": ";
    if (!key.empty()) out << key << ": ";
    out << message;
    lines_.push_back(out.str());
  }
  [[nodiscard]] bool empty() const { return lines_.empty(); }
  void throw_if_any() const {
    if (lines_.empty()) return;
    std::string message = "invalid parameter space (" + std::to_string(lines_.size()) +
                          (lines_.size() == 1 ? " problem):" : " problems):");
    for (const std::string& l : lines_) message += "\n  " + l;
    throw DseError(message);
  }

 private:
  std::string file_;
  std::vector<std::string> lines_;
};

const ParamDescription* find_description(const std::vector<ParamDescription>& descs,
                                         const std::string& name) {
  for (const ParamDescription& d : descs) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

std::string known_names(const std::vector<ParamDescription>& descs) {
  std::string names;
  for (const ParamDescription& d : descs) {
    if (!names.empty()) names += ", ";
    names += d.name;
  }
  return names;
}

// A scalar YAML node as a value of the described type; nullopt (and a problem) if it is not one.
std::optional<ParamValue> node_value(const YAML::Node& node, const ParamDescription& d,
                                     const std::string& key, Problems& problems) {
  if (!node.IsScalar()) {
    problems.add(node, key, "expected a " + type_name(d.type) + " value");
    return std::nullopt;
  }
  try {
    return parse_value(node.Scalar(), d);
  } catch (const DseError& e) {
    problems.add(node, key, e.what());
    return std::nullopt;
  }
}

// Checks a typed value against the description's range or choices.
bool check_in_domain(const ParamValue& value, const ParamDescription& d, const YAML::Node& at,
                     const std::string& key, Problems& problems, bool check_listed = true) {
  if (d.type == ParamType::kInt || d.type == ParamType::kReal) {
    const double v = d.type == ParamType::kInt ? static_cast<double>(std::get<std::int64_t>(value))
                                               : std::get<double>(value);
    if (v < d.min || v > d.max) {
      std::ostringstream out;
      out << format_value(value) << " is outside the pipeline's range " << legal_values(d);
      problems.add(at, key, out.str());
      return false;
    }
  }
  if (check_listed && d.type != ParamType::kChoice && !d.choices.empty()) {
    // A numeric parameter that only takes listed values (e.g. a downsampling factor 1, 2, 4, 8).
    const std::string s = format_value(value);
    if (std::find(d.choices.begin(), d.choices.end(), s) == d.choices.end()) {
      std::string listed;
      for (const std::string& c : d.choices) listed += " " + c;
      problems.add(at, key, s + " is not one of the pipeline's values" + listed);
      return false;
    }
  }
  if (d.type == ParamType::kChoice) {
    const std::string& s = std::get<std::string>(value);
    if (std::find(d.choices.begin(), d.choices.end(), s) == d.choices.end()) {
      problems.add(at, key, "'" + s + "' is not " + legal_values(d));
      return false;
    }
  }
  return true;
}

void check_dim_keys(const YAML::Node& node, const std::string& key, Problems& problems) {
  for (const auto& entry : node) {
    const std::string k = entry.first.as<std::string>("");
    if (k != "min" && k != "max" && k != "scale" && k != "choices") {
      problems.add(entry.first, key, "unknown key '" + k + "' (expected min, max, scale or choices)");
    }
  }
}

// {choices: [...]}: every listed value typed, in the domain and listed once.
void parse_choices_dim(const YAML::Node& node, const ParamDescription& d, const std::string& key,
                       ParamDim dim, ParamSpace& space, Problems& problems) {
  dim.kind = ParamDim::Kind::kChoices;
  const YAML::Node choices = node["choices"];
  if (!choices.IsSequence()) {
    problems.add(choices, key + ".choices", "expected a list of values");
    return;
  }
  if (choices.size() == 0) {
    problems.add(choices, key + ".choices", "empty list of choices (nothing to sample)");
    return;
  }
  std::set<std::string> seen;
  for (const YAML::Node& c : choices) {
    std::optional<ParamValue> v = node_value(c, d, key + ".choices", problems);
    if (!v || !check_in_domain(*v, d, c, key + ".choices", problems)) continue;
    if (!seen.insert(format_value(*v)).second) {
      problems.add(c, key + ".choices", "duplicate choice " + format_value(*v));
      continue;
    }
    dim.choices.push_back(*v);
  }
  if (dim.choices.size() == choices.size()) space.dims.push_back(std::move(dim));
}

// The optional scale: of a range; false (and a problem) when it is not linear or a usable log.
bool parse_scale(const YAML::Node& node, const std::string& key, ParamDim& dim,
                 Problems& problems) {
  if (const YAML::Node scale = node["scale"]) {
    const std::string s = scale.IsScalar() ? scale.Scalar() : "";
    if (s == "log") {
      dim.log_scale = true;
      if (dim.min <= 0.0) {
        problems.add(scale, key + ".scale", "log scale needs min > 0");
        return false;
      }
    } else if (s != "linear") {
      problems.add(scale, key + ".scale", "expected linear or log");
      return false;
    }
  }
  return true;
}

// {min: A, max: B[, scale: log]} of an int or real parameter.
void parse_range_dim(const YAML::Node& node, const ParamDescription& d, const std::string& key,
                     ParamDim dim, ParamSpace& space, Problems& problems) {
  dim.kind = ParamDim::Kind::kRange;
  if (!node["min"] || !node["max"]) {
    problems.add(node, key, "a range needs both min and max");
    return;
  }
  const std::optional<ParamValue> lo = node_value(node["min"], d, key + ".min", problems);
  const std::optional<ParamValue> hi = node_value(node["max"], d, key + ".max", problems);
  if (!lo || !hi) return;
  const bool lo_ok = check_in_domain(*lo, d, node["min"], key + ".min", problems, false);
  const bool hi_ok = check_in_domain(*hi, d, node["max"], key + ".max", problems, false);
  auto as_double = [&](const ParamValue& v) {
    return d.type == ParamType::kInt ? static_cast<double>(std::get<std::int64_t>(v))
                                     : std::get<double>(v);
  };
  dim.min = as_double(*lo);
  dim.max = as_double(*hi);
  if (dim.min > dim.max) {
    problems.add(node, key,
                 "empty range: min " + format_value(*lo) + " > max " + format_value(*hi));
    return;
  }
  if (!parse_scale(node, key, dim, problems)) return;
  if (!lo_ok || !hi_ok) return;
  if (!d.choices.empty()) {
    // The pipeline lists the legal values: the range means those listed values inside it.
    for (const std::string& c : d.choices) {
      const ParamValue v = parse_value(c, d);
      const double x = as_double(v);
      if (x >= dim.min && x <= dim.max) dim.choices.push_back(v);
    }
    dim.kind = ParamDim::Kind::kChoices;
    if (dim.choices.empty()) {
      problems.add(node, key, "no value the pipeline accepts lies in this range");
      return;
    }
  }
  space.dims.push_back(std::move(dim));
}

void parse_dim(const std::string& name, const YAML::Node& node, const ParamDescription& d,
               ParamSpace& space, Problems& problems) {
  const std::string key = "params." + name;
  if (!node.IsMap()) {
    problems.add(node, key, "expected {min: A, max: B[, scale: log]} or {choices: [...]}");
    return;
  }
  ParamDim dim;
  dim.name = name;
  dim.type = d.type;
  dim.line = node.Mark().line + 1;
  const bool has_choices = static_cast<bool>(node["choices"]);
  const bool has_range = node["min"] || node["max"] || node["scale"];
  check_dim_keys(node, key, problems);
  if (has_choices && has_range) {
    problems.add(node, key, "give either a range (min/max) or choices, not both");
    return;
  }
  if (has_choices) {
    parse_choices_dim(node, d, key, std::move(dim), space, problems);
    return;
  }
  if (d.type != ParamType::kInt && d.type != ParamType::kReal) {
    problems.add(node, key, "a " + type_name(d.type) + " parameter takes choices: [...], not a range");
    return;
  }
  parse_range_dim(node, d, key, std::move(dim), space, problems);
}

// The sections of a space file below each collect their problems; only load_root throws. They take
// `root` as a YAML::Node handle (shared, not a copy of the tree) so that its non-const operator[]
// stays the one the parser has always used.
YAML::Node load_root(std::string_view yaml_text, Problems& problems) {
  YAML::Node root;
  try {
    // Every document, so that a second one (after "---") is refused, not silently ignored.
    const std::vector<YAML::Node> documents = YAML::LoadAll(std::string(yaml_text));
    if (documents.size() > 1) {
      problems.add_line(documents[1].Mark().line + 1, "",
                        "the file holds " + std::to_string(documents.size()) +
                            " YAML documents; a space file is one (the second starts here)");
      problems.throw_if_any();
    }
    if (!documents.empty()) root = documents.front();
  } catch (const YAML::Exception& e) {
    problems.add_line(e.mark.line + 1, "", "not valid YAML: " + e.msg);
    problems.throw_if_any();
  }
  if (!root.IsMap()) {
    problems.add_line(1, "", "expected a YAML map with format, params, fixed, keep_every, gate");
    problems.throw_if_any();
  }
  return root;
}

void check_top_keys(YAML::Node root, Problems& problems) {
  for (const auto& entry : root) {
    const std::string k = entry.first.IsScalar() ? entry.first.Scalar() : "";
    if (k != "format" && k != "pipeline" && k != "params" && k != "fixed" && k != "keep_every" &&
        k != "gate") {
      problems.add(entry.first, k,
                   "unknown key (expected format, pipeline, params, fixed, keep_every, gate)");
    }
  }
}

void parse_format_and_pipeline(YAML::Node root, const std::string& pipeline_name,
                               ParamSpace& space, Problems& problems) {
  const YAML::Node format = root["format"];
  if (!format) {
    problems.add_line(1, "format", "missing (expected 'format: slamadapt-space/1')");
  } else if (!format.IsScalar() || format.Scalar() != "slamadapt-space/1") {
    problems.add(format, "format", "expected slamadapt-space/1");
  }
  if (const YAML::Node pipeline = root["pipeline"]) {
    space.pipeline = pipeline.IsScalar() ? pipeline.Scalar() : "";
    if (space.pipeline.empty()) {
      problems.add(pipeline, "pipeline", "expected a pipeline name");
    } else if (!pipeline_name.empty() && space.pipeline != pipeline_name) {
      problems.add(pipeline, "pipeline",
                   "the space is for '" + space.pipeline + "' but the pipeline is '" +
                       pipeline_name + "'");
    }
  }
}

void parse_params(const YAML::Node& params, const std::vector<ParamDescription>& descriptions,
                  ParamSpace& space, Problems& problems) {
  if (!params.IsMap()) {
    problems.add(params, "params", "expected a map of parameter name -> range or choices");
    return;
  }
  for (const auto& entry : params) {
    const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : "";
    const ParamDescription* d = find_description(descriptions, name);
    if (d == nullptr) {
      problems.add(entry.first, "params." + name,
                   "the pipeline has no parameter of this name (it has: " +
                       known_names(descriptions) + ")");
      continue;
    }
    parse_dim(name, entry.second, *d, space, problems);
  }
}

void parse_fixed(YAML::Node root, const YAML::Node& fixed,
                 const std::vector<ParamDescription>& descriptions, ParamSpace& space,
                 Problems& problems) {
  if (!fixed.IsMap()) {
    problems.add(fixed, "fixed", "expected a map of parameter name -> value");
    return;
  }
  for (const auto& entry : fixed) {
    const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : "";
    const std::string key = "fixed." + name;
    const ParamDescription* d = find_description(descriptions, name);
    if (d == nullptr) {
      problems.add(entry.first, key,
                   "the pipeline has no parameter of this name (it has: " +
                       known_names(descriptions) + ")");
      continue;
    }
    if (root["params"] && root["params"].IsMap() && root["params"][name]) {
      problems.add(entry.first, key, "is also explored under params (choose one)");
      continue;
    }
    std::optional<ParamValue> v = node_value(entry.second, *d, key, problems);
    if (v && check_in_domain(*v, *d, entry.second, key, problems)) space.fixed[name] = *v;
  }
}

void parse_gate(const YAML::Node& gate, ParamSpace& space, Problems& problems) {
  if (!gate.IsScalar() || gate.Scalar().empty()) {
    problems.add(gate, "gate", "expected 'fixed' or a budget gate spec such as budget:photometric");
  } else if (gate.Scalar() != "fixed" && gate.Scalar().rfind("budget", 0) != 0) {
    problems.add(gate, "gate",
                 "'" + gate.Scalar() + "': expected fixed or budget[:MEASURES][@guard] (the "
                 "runtime's budget gate, as slamadapt run --gate)");
  } else if (gate.Scalar() != "fixed") {
    space.gate = gate.Scalar();
  }
}

void parse_keep_every(const YAML::Node& keep, ParamSpace& space, Problems& problems) {
  space.keep_every.clear();
  if (!keep.IsSequence() || keep.size() == 0) {
    problems.add(keep, "keep_every", "expected a non-empty list of integers >= 1");
    return;
  }
  for (const YAML::Node& k : keep) {
    int value = 0;
    const std::string text = k.IsScalar() ? k.Scalar() : "";
    const auto r = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() || value < 1) {
      problems.add(k, "keep_every", "'" + text + "' is not an integer >= 1");
      continue;
    }
    if (std::find(space.keep_every.begin(), space.keep_every.end(), value) !=
        space.keep_every.end()) {
      problems.add(k, "keep_every", "duplicate value " + text);
      continue;
    }
    space.keep_every.push_back(value);
  }
  std::sort(space.keep_every.begin(), space.keep_every.end());
}

}  // namespace

slam::ParamSet default_params(const std::vector<slam::ParamDescription>& descs) {
  slam::ParamSet set;
  for (const slam::ParamDescription& d : descs) set[d.name] = d.default_value;
  return set;
}

std::string format_value(const slam::ParamValue& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double x) const {
      // Shortest text that reads back to the same double.
      char buffer[64];
      const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
      std::string text(buffer, result.ptr);
      if (text.find_first_of(".eEn") == std::string::npos) text += ".0";  // keep it a real
      return text;
    }
    std::string operator()(const std::string& s) const { return s; }
  };
  return std::visit(Visitor{}, value);
}

slam::ParamValue parse_value(std::string_view text, const slam::ParamDescription& d) {
  const std::string t(text);
  auto fail = [&](const std::string& what) -> DseError {
    return DseError("'" + t + "' is not " + what + " (parameter " + d.name + ", " +
                    type_name(d.type) + " " + legal_values(d) + ")");
  };
  switch (d.type) {
    case ParamType::kBool:
      if (t == "true" || t == "True" || t == "1") return true;
      if (t == "false" || t == "False" || t == "0") return false;
      throw fail("a bool");
    case ParamType::kInt: {
      std::int64_t v = 0;
      const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
      if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) throw fail("an integer");
      return v;
    }
    case ParamType::kReal: {
      double v = 0.0;
      const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
      if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
        throw fail("a finite real number");
      }
      return v;
    }
    case ParamType::kChoice:
      if (t.empty()) throw fail("a choice");
      return t;
  }
  throw fail("a value");
}

ParamSpace parse_param_space(std::string_view yaml_text, const std::string& file,
                             const std::vector<slam::ParamDescription>& descriptions,
                             const std::string& pipeline_name) {
  Problems problems(file);
  YAML::Node root = load_root(yaml_text, problems);
  ParamSpace space;
  space.file = file;
  space.descriptions = descriptions;
  check_top_keys(root, problems);
  parse_format_and_pipeline(root, pipeline_name, space, problems);
  if (const YAML::Node params = root["params"]) parse_params(params, descriptions, space, problems);
  if (const YAML::Node fixed = root["fixed"]) {
    parse_fixed(root, fixed, descriptions, space, problems);
  }
  if (const YAML::Node gate = root["gate"]) parse_gate(gate, space, problems);
  if (const YAML::Node keep = root["keep_every"]) parse_keep_every(keep, space, problems);
  problems.throw_if_any();
  return space;
}

ParamSpace load_param_space(const std::filesystem::path& path,
                            const std::vector<slam::ParamDescription>& descriptions,
                            const std::string& pipeline_name) {
  std::string text;
  if (const std::string why = read_input_file(path, kMaxProfileFileBytes, text); !why.empty()) {
    throw DseError(path.string() + ": cannot read the parameter-space file: it " + why);
  }
  return parse_param_space(text, path.string(), descriptions, pipeline_name);
}

}  // namespace slamadapt::profiles
