// The section parsers of the profile parser: provenance, run, divergence, objectives and the
// profiles (name, params checked against the pipeline's parameters, bound, metrics).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "profile_parser.hpp"
#include "profile_yaml.hpp"
#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles::detail {
namespace {

const std::vector<std::string>& known_metric_names() {
  static const std::vector<std::string> names = {"ate_m", "time_per_frame_ms", "memory_mb",
                                                 "energy_j_per_frame", "rpe_m"};
  return names;
}

}  // namespace

void ProfileParser::parse_provenance(const YAML::Node& node, Provenance& out) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, "provenance", {"dataset", "method", "date", "command", "energy_source"},
                fields)) {
    return;
  }
  if (const YAML::Node* f = require(fields, node, "provenance", "dataset")) {
    read_string(*f, "provenance.dataset", out.dataset);
  }
  if (const YAML::Node* f = require(fields, node, "provenance", "method")) {
    read_string(*f, "provenance.method", out.method);
  }
  if (const YAML::Node* f = require(fields, node, "provenance", "date")) {
    read_string(*f, "provenance.date", out.date);
  }
  if (const YAML::Node* f = field(fields, "command")) {
    read_string(*f, "provenance.command", out.command, true);
  }
  if (const YAML::Node* f = field(fields, "energy_source")) {
    if (read_string(*f, "provenance.energy_source", out.energy_source) &&
        out.energy_source != "rapl" && out.energy_source != "modelled") {
      error(*f, "provenance.energy_source",
            "'" + out.energy_source + "': expected rapl or modelled");
    }
  }
}

// The gate spec is checked by the run that takes it (the spec grammar is the runtime's).
void ProfileParser::parse_run(const YAML::Node& node, RunSettings& out) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, "run", {"gate", "switch_cost", "down_margin", "down_dwell_s"}, fields)) return;
  if (const YAML::Node* f = field(fields, "gate")) read_string(*f, "run.gate", out.gate);
  if (const YAML::Node* f = field(fields, "switch_cost")) {
    if (read_string(*f, "run.switch_cost", out.switch_cost) &&
        !policies::parse_cost_metric(out.switch_cost)) {
      error(*f, "run.switch_cost",
            "'" + out.switch_cost + "': expected " + policies::kCostMetricNames);
    }
  }
  double v = 0.0;
  if (const YAML::Node* f = field(fields, "down_margin")) {
    if (read_number(*f, "run.down_margin", v, unit_interval)) out.down_margin = v;
  }
  if (const YAML::Node* f = field(fields, "down_dwell_s")) {
    if (read_number(*f, "run.down_dwell_s", v, non_negative)) out.down_dwell_s = v;
  }
}

// camera: {width, height, fx, fy, cx, cy}, every key required, sizes and focal lengths positive.
void ProfileParser::parse_camera(const YAML::Node& node, CameraInfo& out) {
  const std::vector<std::string> keys = {"width", "height", "fx", "fy", "cx", "cy"};
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, "camera", keys, fields)) return;
  CameraInfo c;
  double* values[] = {nullptr, nullptr, &c.fx, &c.fy, &c.cx, &c.cy};
  bool ok = true;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const YAML::Node* f = require(fields, node, "camera", keys[i]);
    double v = 0.0;
    if (f == nullptr || !read_number(*f, "camera." + keys[i], v, i < 4 ? positive : non_negative)) {
      ok = false;
      continue;
    }
    if (i < 2 && (v != std::floor(v) || v > 100000.0)) {
      error(*f, "camera." + keys[i], "expected a whole number of pixels");
      ok = false;
      continue;
    }
    if (i == 0) c.width = static_cast<int>(v);
    else if (i == 1) c.height = static_cast<int>(v);
    else *values[i] = v;
  }
  if (ok) out = c;
}

// difficulty: {frames, intensity: {p50, p95, max}, depth: {p50, p95, max}}, every key required,
// frames a positive whole number, each range finite with 0 <= p50 <= p95 <= max.
void ProfileParser::parse_difficulty(const YAML::Node& node, DifficultyInfo& out) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, "difficulty", {"frames", "intensity", "depth"}, fields)) return;
  DifficultyInfo d;
  bool ok = true;
  double frames = 0.0;
  if (const YAML::Node* f = require(fields, node, "difficulty", "frames")) {
    if (!read_number(*f, "difficulty.frames", frames, positive)) {
      ok = false;
    } else if (frames != std::floor(frames) || frames > 1e12) {
      error(*f, "difficulty.frames", "expected a whole number of frames");
      ok = false;
    }
  } else {
    ok = false;
  }
  d.frames = static_cast<std::int64_t>(frames);
  for (const char* component : {"intensity", "depth"}) {
    const std::string path = std::string("difficulty.") + component;
    const YAML::Node* f = require(fields, node, "difficulty", component);
    std::vector<std::pair<std::string, YAML::Node>> range;
    if (f == nullptr || !read_map(*f, path, {"p50", "p95", "max"}, range)) {
      ok = false;
      continue;
    }
    DifficultyRange& r = component == std::string("intensity") ? d.intensity : d.depth;
    double* values[] = {&r.p50, &r.p95, &r.max};
    const char* keys[] = {"p50", "p95", "max"};
    bool range_ok = true;
    for (int i = 0; i < 3; ++i) {
      const YAML::Node* v = require(range, *f, path, keys[i]);
      if (v == nullptr || !read_number(*v, join(path, keys[i]), *values[i], non_negative)) {
        range_ok = false;
      }
    }
    if (range_ok && !(r.p50 <= r.p95 && r.p95 <= r.max)) {
      error(*f, path, "expected p50 <= p95 <= max");
      range_ok = false;
    }
    ok = ok && range_ok;
  }
  if (ok) out = d;
}

void ProfileParser::parse_divergence(const YAML::Node& node, DivergenceInfo& out) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, "divergence",
                {"intensity", "depth", "stride", "statistic", "window_frames", "quantile", "bound"},
                fields)) {
    return;
  }
  if (const YAML::Node* f = field(fields, "intensity")) {
    read_string(*f, "divergence.intensity", out.intensity);
  }
  if (const YAML::Node* f = field(fields, "depth")) read_string(*f, "divergence.depth", out.depth);
  const YAML::Node* statistic_node = field(fields, "statistic");
  if (statistic_node) {
    if (read_string(*statistic_node, "divergence.statistic", out.statistic)) {
      const std::string& s = out.statistic;
      double q = 0.0;
      const bool quantile = s.size() > 1 && s[0] == 'p' && parse_real_text(s.substr(1), q) &&
                            q > 0.0 && q <= 100.0;
      if (s != "max" && s != "mean" && !quantile && !out.window_bounds()) {
        error(*statistic_node, "divergence.statistic",
              "'" + s + "' is not a statistic (expected raw or window_quantile for window "
              "bounds; max, mean or pNN with 0 < NN <= 100 for whole-stream bounds)");
      }
    }
  }
  const bool window_quantile = out.statistic == "window_quantile";
  const YAML::Node* stride_node = field(fields, "stride");
  if (stride_node) {
    if (read_string(*stride_node, "divergence.stride", out.stride) &&
        !policies::parse_divergence_stride(out.stride)) {
      error(*stride_node, "divergence.stride",
            "'" + out.stride + "' is not a stride (expected kept or consecutive)");
    }
  } else if (out.window_bounds()) {
    error(node, "divergence.stride",
          "missing: window bounds (statistic " + out.statistic + ") need the stride they were "
          "measured at (kept or consecutive)");
  }
  if (const YAML::Node* f = field(fields, "window_frames")) {
    double w = 0.0;
    if (read_number(*f, "divergence.window_frames", w, [](double v) {
          return v >= 1.0 && v <= policies::kMaxStatisticWindow && v == std::floor(v)
                     ? ""
                     : "must be an integer in [1, 64]";
        })) {
      out.window_frames = static_cast<int>(w);
    }
    if (!window_quantile) {
      error(*f, "divergence.window_frames", "only with statistic window_quantile");
    }
  } else if (window_quantile) {
    error(node, "divergence.window_frames", "missing: statistic window_quantile needs it");
  }
  if (const YAML::Node* f = field(fields, "quantile")) {
    double q = 0.0;
    if (read_number(*f, "divergence.quantile", q, unit_interval)) out.quantile = q;
    if (!window_quantile) error(*f, "divergence.quantile", "only with statistic window_quantile");
  } else if (window_quantile) {
    error(node, "divergence.quantile", "missing: statistic window_quantile needs it");
  }
  if (const YAML::Node* f = field(fields, "bound")) {
    std::vector<std::pair<std::string, YAML::Node>> bound;
    if (read_map(*f, "divergence.bound", {"window_s", "quantile"}, bound)) {
      double v = 0.0;
      if (const YAML::Node* b = require(bound, *f, "divergence.bound", "window_s")) {
        if (read_number(*b, "divergence.bound.window_s", v, positive)) out.bound_window_s = v;
      }
      if (const YAML::Node* b = require(bound, *f, "divergence.bound", "quantile")) {
        if (read_number(*b, "divergence.bound.quantile", v, unit_interval)) out.bound_quantile = v;
      }
    }
  }
}

void ProfileParser::parse_objectives(const YAML::Node& node, std::vector<std::string>& out,
                                     std::vector<YAML::Node>& nodes) {
  if (!node.IsSequence()) {
    error(node, "objectives", std::string("expected a list of metric names, got ") + kind_name(node));
    return;
  }
  if (node.size() == 0) error(node, "objectives", "must name at least one metric");
  std::size_t k = 0;
  for (const YAML::Node& item : node) {
    const std::string path = "objectives[" + std::to_string(k++) + "]";
    std::string name;
    if (!read_string(item, path, name)) continue;
    if (std::find(out.begin(), out.end(), name) != out.end()) {
      error(item, path, "objective '" + name + "' listed twice");
      continue;
    }
    out.push_back(name);
    nodes.push_back(item);
  }
}

void ProfileParser::parse_profiles(const YAML::Node& node, std::vector<Profile>& out,
                                   std::vector<YAML::Node>& nodes) {
  if (!node.IsSequence()) {
    error(node, "profiles", std::string("expected a list of profiles, got ") + kind_name(node));
    return;
  }
  if (node.size() == 0) error(node, "profiles", "must hold at least one profile");
  if (node.size() > kMaxProfiles) {
    error(node, "profiles",
          std::to_string(node.size()) + " profiles: at most " + std::to_string(kMaxProfiles) +
              " are supported (a Pareto front, not a table of DSE samples; keep its front: "
              "slamadapt dse writes one)");
    return;
  }
  std::size_t k = 0;
  std::map<std::string, std::size_t> names;
  for (const YAML::Node& item : node) {
    const std::string path = "profiles[" + std::to_string(k++) + "]";
    Profile p;
    if (!parse_profile(item, path, p)) continue;
    if (!p.name.empty()) {
      const auto [it, inserted] = names.emplace(p.name, k - 1);
      if (!inserted) {
        error(item, path + ".name",
              "duplicate profile name '" + p.name + "' (also profiles[" +
                  std::to_string(it->second) + "])");
      }
    }
    out.push_back(std::move(p));
    nodes.push_back(item);
  }
}

bool ProfileParser::parse_profile(const YAML::Node& node, const std::string& path, Profile& p) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, path, {"name", "params", "keep_fraction", "ms_bound", "metrics"}, fields)) {
    return false;
  }
  if (const YAML::Node* f = require(fields, node, path, "name")) read_string(*f, path + ".name", p.name);
  if (const YAML::Node* f = field(fields, "params")) parse_params(*f, path + ".params", p.params);
  if (const YAML::Node* f = field(fields, "keep_fraction")) {
    double v = 0.0;
    if (read_number(*f, path + ".keep_fraction", v, unit_interval)) p.keep_fraction = v;
  }
  if (const YAML::Node* f = require(fields, node, path, "ms_bound")) {
    const std::string bpath = path + ".ms_bound";
    std::vector<std::pair<std::string, YAML::Node>> bound;
    if (read_map(*f, bpath, {"intensity", "depth"}, bound)) {
      if (const YAML::Node* v = require(bound, *f, bpath, "intensity")) {
        read_number(*v, bpath + ".intensity", p.ms_bound.intensity, non_negative);
      }
      if (const YAML::Node* v = require(bound, *f, bpath, "depth")) {
        read_number(*v, bpath + ".depth", p.ms_bound.depth, non_negative);
      }
    }
  }
  if (const YAML::Node* f = require(fields, node, path, "metrics")) parse_metrics(*f, path + ".metrics", p.metrics);
  return true;
}

void ProfileParser::parse_metrics(const YAML::Node& node, const std::string& path, Metrics& m) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(node, path, known_metric_names(), fields, Severity::kWarning)) return;
  if (const YAML::Node* v = require(fields, node, path, "ate_m")) {
    read_number(*v, path + ".ate_m", m.ate_m, non_negative);
  }
  if (const YAML::Node* v = require(fields, node, path, "time_per_frame_ms")) {
    read_number(*v, path + ".time_per_frame_ms", m.time_per_frame_ms, positive);
  }
  auto optional_metric = [&](const char* name, std::optional<double>& target) {
    if (const YAML::Node* v = field(fields, name)) {
      double value = 0.0;
      if (read_number(*v, path + "." + name, value, non_negative)) target = value;
    }
  };
  optional_metric("memory_mb", m.memory_mb);
  optional_metric("energy_j_per_frame", m.energy_j_per_frame);
  optional_metric("rpe_m", m.rpe_m);
  for (const auto& [name, value] : fields) {
    const auto& known = known_metric_names();
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    double v = 0.0;
    if (read_number(value, path + "." + name, v, finite)) m.extra[name] = v;
  }
}

void ProfileParser::parse_params(const YAML::Node& node,
                                 const std::string& path,
                                 slam::ParamSet& out) {
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (node.IsNull()) return;  // "params:" with nothing: all defaults
  if (!read_map(node, path, {}, fields)) return;
  for (const auto& field_pair : fields) {
    const std::string& name = field_pair.first;
    const YAML::Node& value = field_pair.second;
    const std::string key = path + "." + name;
    if (!value.IsScalar()) {
      error(value, key, std::string("a parameter value must be a scalar, got ") + kind_name(value));
      continue;
    }
    const Scalar s = classify(value);
    if (pipeline_ == nullptr) {
      switch (s.kind) {
        case Scalar::Kind::kNull: error(value, key, "has no value"); break;
        case Scalar::Kind::kBool: out[name] = s.b; break;
        case Scalar::Kind::kInt: out[name] = s.i; break;
        case Scalar::Kind::kReal:
          if (std::isfinite(s.r)) {
            out[name] = s.r;
          } else {
            error(value, key, "value " + s.text + " out of range: must be finite");
          }
          break;
        case Scalar::Kind::kString: out[name] = s.text; break;
      }
      continue;
    }
    const auto& descriptions = pipeline_->params;
    const auto it = std::find_if(descriptions.begin(), descriptions.end(),
                                 [&](const slam::ParamDescription& d) { return d.name == name; });
    if (it == descriptions.end()) {
      std::string known;
      for (const auto& d : descriptions) known += (known.empty() ? "" : ", ") + d.name;
      error(value, key, "pipeline '" + pipeline_->name + "' has no parameter '" + name +
                            "' (it has: " + known + ")");
      continue;
    }
    check_param(*it, value, s, key, out);
  }
}

void ProfileParser::check_param(const slam::ParamDescription& d,
                                const YAML::Node& node,
                                const Scalar& s,
                                const std::string& key,
                                slam::ParamSet& out) {
  std::ostringstream range;
  range << "[" << d.min << ", " << d.max << "]" << (d.unit.empty() ? "" : " " + d.unit);
  switch (d.type) {
    case slam::ParamType::kBool:
      if (s.kind != Scalar::Kind::kBool) {
        error(node, key, std::string("expected true or false, got ") + kind_name(node) + " '" +
                             s.text + "'");
        return;
      }
      out[d.name] = s.b;
      return;
    case slam::ParamType::kInt:
      if (s.kind != Scalar::Kind::kInt) {
        error(node, key, std::string("expected an integer, got ") + kind_name(node) + " '" +
                             s.text + "'");
        return;
      }
      if (!d.choices.empty()) {
        // An integer parameter with a list of allowed values (e.g. {"1", "2", "4", "8"}).
        const bool listed = std::any_of(d.choices.begin(), d.choices.end(), [&](const auto& c) {
          std::int64_t allowed = 0;
          return parse_int_text(c, allowed) && allowed == s.i;
        });
        if (!listed) {
          std::string choices;
          for (const auto& c : d.choices) choices += (choices.empty() ? "" : ", ") + c;
          error(node, key, "value " + s.text + " is not one of: " + choices);
          return;
        }
      } else if (static_cast<double>(s.i) < d.min || static_cast<double>(s.i) > d.max) {
        error(node, key, "value " + s.text + " out of range " + range.str());
        return;
      }
      out[d.name] = s.i;
      return;
    case slam::ParamType::kReal:
      if (s.kind != Scalar::Kind::kInt && s.kind != Scalar::Kind::kReal) {
        error(node, key, std::string("expected a number, got ") + kind_name(node) + " '" +
                             s.text + "'");
        return;
      }
      if (!std::isfinite(s.r) || s.r < d.min || s.r > d.max) {
        error(node, key, "value " + s.text + " out of range " + range.str());
        return;
      }
      out[d.name] = s.r;
      return;
    case slam::ParamType::kChoice: {
      if (std::find(d.choices.begin(), d.choices.end(), s.text) == d.choices.end()) {
        std::string choices;
        for (const auto& c : d.choices) choices += (choices.empty() ? "" : ", ") + c;
        error(node, key, "'" + s.text + "' is not one of: " + choices);
        return;
      }
      out[d.name] = s.text;
      return;
    }
  }
}

}  // namespace slamadapt::profiles::detail
