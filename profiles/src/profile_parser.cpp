// The profile file parser and validator (parse_profile_text).
//
// The parser walks the YAML tree once, collecting every problem as a Diagnostic with the node's
// Mark (line/column) and the key path, and builds the ProfileFile alongside; the result is
// returned only when no error was found. Maps are read by iterating their pairs (not by lookup),
// so that duplicate keys and unknown keys are seen.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "profile_yaml.hpp"
#include "slamadapt/policies/profile_switcher.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles {
namespace {

using detail::classify;
using detail::first_invalid_utf8;
using detail::kind_name;
using detail::parse_int_text;
using detail::parse_real_text;
using detail::Scalar;
using Severity = Diagnostic::Severity;

const std::vector<std::string>& known_metric_names() {
  static const std::vector<std::string> names = {"ate_m", "time_per_frame_ms", "memory_mb",
                                                 "energy_j_per_frame", "rpe_m"};
  return names;
}

class Parser {
 public:
  Parser(std::string file, const PipelineInfo* pipeline)
      : file_(std::move(file)), pipeline_(pipeline) {}

  LoadResult run(std::string_view text) {
    LoadResult result;
    // YAML is Unicode text; bytes that are not UTF-8 would not survive a write/read round trip.
    if (const std::optional<std::size_t> bad = first_invalid_utf8(text)) {
      YAML::Mark mark;
      mark.pos = static_cast<int>(*bad);
      mark.line = static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(*bad), '\n'));
      const std::size_t line_start = text.rfind('\n', *bad == 0 ? 0 : *bad - 1);
      mark.column = static_cast<int>(line_start == std::string_view::npos || *bad == 0 ? *bad : *bad - line_start - 1);
      add(Severity::kError, mark, "", "the file is not valid UTF-8 text (byte " + std::to_string(*bad) + ")");
      return finish(std::move(result), std::nullopt);
    }
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text));
    } catch (const YAML::Exception& e) {
      add(Severity::kError, e.mark, "", "not valid YAML: " + e.msg);
      return finish(std::move(result), std::nullopt);
    }
    ProfileFile out;
    try {
      parse_root(root, out);
    } catch (const YAML::Exception& e) {
      // yaml-cpp can still throw on access to odd trees; report it rather than crash.
      add(Severity::kError, e.mark, "", "cannot read the YAML tree: " + e.msg);
    }
    return finish(std::move(result), std::move(out));
  }

 private:
  // Marks are 0-based; yaml-cpp uses -1 for "no position".
  void add(Severity severity, const YAML::Mark& mark, const std::string& key, std::string message) {
    Diagnostic d;
    d.severity = severity;
    d.file = file_;
    d.line = mark.line >= 0 ? mark.line + 1 : 0;
    d.column = mark.column >= 0 ? mark.column + 1 : 0;
    d.key = key;
    d.message = std::move(message);
    diagnostics_.push_back(std::move(d));
  }
  void error(const YAML::Node& node, const std::string& key, std::string message) {
    add(Severity::kError, node.IsDefined() ? node.Mark() : YAML::Mark::null_mark(), key,
        std::move(message));
  }
  void warning(const YAML::Node& node, const std::string& key, std::string message) {
    add(Severity::kWarning, node.IsDefined() ? node.Mark() : YAML::Mark::null_mark(), key,
        std::move(message));
  }

  LoadResult finish(LoadResult result, std::optional<ProfileFile> file) {
    std::stable_sort(diagnostics_.begin(), diagnostics_.end(),
                     [](const Diagnostic& a, const Diagnostic& b) {
                       return std::make_pair(a.line, a.column) < std::make_pair(b.line, b.column);
                     });
    result.diagnostics = std::move(diagnostics_);
    if (result.error_count() == 0 && file) result.file = std::move(file);
    return result;
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  // Reads the pairs of a mapping into `fields`, reporting non-string keys, duplicates and keys not
  // in `allowed` (unless `allowed` is empty: any key). Returns false when `node` is not a mapping.
  bool read_map(const YAML::Node& node, const std::string& path,
                const std::vector<std::string>& allowed,
                std::vector<std::pair<std::string, YAML::Node>>& fields,
                Severity unknown_severity = Severity::kError) {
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

  static const YAML::Node* field(const std::vector<std::pair<std::string, YAML::Node>>& fields,
                                 const std::string& name) {
    for (const auto& [k, v] : fields) {
      if (k == name) return &v;
    }
    return nullptr;
  }

  const YAML::Node* require(const std::vector<std::pair<std::string, YAML::Node>>& fields,
                            const YAML::Node& parent, const std::string& path,
                            const std::string& name) {
    const YAML::Node* f = field(fields, name);
    if (f == nullptr) error(parent, join(path, name), "missing required key '" + name + "'");
    return f;
  }

  bool read_string(const YAML::Node& node, const std::string& path, std::string& out,
                   bool allow_empty = false) {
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
  bool read_number(const YAML::Node& node, const std::string& path, double& out,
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

  static const char* non_negative(double v) {
    return std::isfinite(v) && v >= 0.0 ? "" : "must be finite and >= 0";
  }
  static const char* positive(double v) {
    return std::isfinite(v) && v > 0.0 ? "" : "must be finite and > 0";
  }
  static const char* finite(double v) { return std::isfinite(v) ? "" : "must be finite"; }
  static const char* unit_interval(double v) {
    return v > 0.0 && v <= 1.0 ? "" : "must be in (0, 1]";
  }

  void parse_root(const YAML::Node& root, ProfileFile& out) {
    if (!root.IsDefined() || root.IsNull()) {
      error(root, "", "the file is empty (expected a mapping starting with 'format: " +
                          std::string(kProfileFormat) + "')");
      return;
    }
    std::vector<std::pair<std::string, YAML::Node>> fields;
    if (!read_map(root, "",
                  {"format", "pipeline", "provenance", "divergence", "run", "objectives",
                   "profiles"},
                  fields)) {
      return;
    }
    if (const YAML::Node* f = require(fields, root, "", "format")) {
      std::string format;
      if (read_string(*f, "format", format) && format != kProfileFormat) {
        const bool ours = format.rfind("slamadapt-profiles/", 0) == 0;
        error(*f, "format", "'" + format + "' is " +
                                (ours ? "a version this program does not read"
                                      : "not a slamadapt profile file format") +
                                " (expected '" + std::string(kProfileFormat) + "')");
      }
    }
    if (const YAML::Node* f = require(fields, root, "", "pipeline")) {
      if (read_string(*f, "pipeline", out.pipeline) && pipeline_ != nullptr &&
          out.pipeline != pipeline_->name) {
        error(*f, "pipeline", "the file is for pipeline '" + out.pipeline + "', not '" +
                                  pipeline_->name + "'");
      }
    }
    if (const YAML::Node* f = require(fields, root, "", "provenance")) parse_provenance(*f, out.provenance);
    if (const YAML::Node* f = field(fields, "divergence")) parse_divergence(*f, out.divergence);
    if (const YAML::Node* f = field(fields, "run")) parse_run(*f, out.run);
    std::vector<YAML::Node> objective_nodes;
    if (const YAML::Node* f = require(fields, root, "", "objectives")) {
      parse_objectives(*f, out.objectives, objective_nodes);
    }
    std::vector<YAML::Node> profile_nodes;
    if (const YAML::Node* f = require(fields, root, "", "profiles")) {
      parse_profiles(*f, out.profiles, profile_nodes);
    }
    check_objectives(out, objective_nodes, profile_nodes);
    check_front(out, profile_nodes);
  }

  void parse_provenance(const YAML::Node& node, Provenance& out) {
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
  void parse_run(const YAML::Node& node, RunSettings& out) {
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

  void parse_divergence(const YAML::Node& node, DivergenceInfo& out) {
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

  void parse_objectives(const YAML::Node& node, std::vector<std::string>& out,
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

  void parse_profiles(const YAML::Node& node, std::vector<Profile>& out,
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

  bool parse_profile(const YAML::Node& node, const std::string& path, Profile& p) {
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

  void parse_metrics(const YAML::Node& node, const std::string& path, Metrics& m) {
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

  void parse_params(const YAML::Node& node, const std::string& path, slam::ParamSet& out) {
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

  void check_param(const slam::ParamDescription& d, const YAML::Node& node, const Scalar& s,
                   const std::string& key, slam::ParamSet& out) {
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

  static std::optional<double> metric_value(const Metrics& m, const std::string& name) {
    if (name == "ate_m") return m.ate_m;
    if (name == "time_per_frame_ms") return m.time_per_frame_ms;
    if (name == "memory_mb") return m.memory_mb;
    if (name == "energy_j_per_frame") return m.energy_j_per_frame;
    if (name == "rpe_m") return m.rpe_m;
    if (const auto it = m.extra.find(name); it != m.extra.end()) return it->second;
    return std::nullopt;
  }

  void check_objectives(const ProfileFile& f, const std::vector<YAML::Node>& objective_nodes,
                        const std::vector<YAML::Node>& profile_nodes) {
    for (std::size_t o = 0; o < f.objectives.size(); ++o) {
      for (std::size_t p = 0; p < f.profiles.size(); ++p) {
        if (!metric_value(f.profiles[p].metrics, f.objectives[o])) {
          error(profile_nodes[p], "profiles[" + std::to_string(p) + "].metrics",
                "profile '" + f.profiles[p].name + "' has no value for objective '" +
                    f.objectives[o] + "' (objectives[" + std::to_string(o) + "], line " +
                    std::to_string(objective_nodes[o].Mark().line + 1) + ")");
        }
      }
    }
  }

  // Pareto consistency: a profile that is no better in every objective (minimised) and in both
  // MS bound components (maximised: a larger bound is more robust), and strictly worse in one, can
  // never be the best choice. That is a warning: the file still loads.
  void check_front(const ProfileFile& f, const std::vector<YAML::Node>& profile_nodes) {
    // Each profile's vector (objectives, then the negated bounds) once, so the pairwise pass below
    // compares plain numbers: O(n^2 k) without allocation (4096 profiles in well under a second).
    const std::size_t n = f.profiles.size();
    const std::size_t dims = f.objectives.size() + 2;
    std::vector<double> vectors(n * dims);
    std::vector<bool> complete(n, true);
    for (std::size_t p = 0; p < n; ++p) {
      double* v = &vectors[p * dims];
      for (std::size_t o = 0; o < f.objectives.size(); ++o) {
        const auto value = metric_value(f.profiles[p].metrics, f.objectives[o]);
        if (!value) {
          complete[p] = false;
          break;
        }
        v[o] = *value;
      }
      v[dims - 2] = -f.profiles[p].ms_bound.intensity;
      v[dims - 1] = -f.profiles[p].ms_bound.depth;
    }
    for (std::size_t j = 0; j < n; ++j) {
      if (!complete[j]) continue;
      const double* b = &vectors[j * dims];
      for (std::size_t i = 0; i < n; ++i) {
        if (i == j || !complete[i]) continue;
        const double* a = &vectors[i * dims];
        bool no_worse = true;
        bool better = false;
        for (std::size_t k = 0; k < dims && no_worse; ++k) {
          no_worse = a[k] <= b[k];
          better = better || a[k] < b[k];
        }
        if (!no_worse || (!better && i > j)) continue;
        const std::string key = "profiles[" + std::to_string(j) + "]";
        if (better) {
          warning(profile_nodes[j], key,
                  "profile '" + f.profiles[j].name + "' is dominated by '" + f.profiles[i].name +
                      "' (no better in any objective or MS bound component): the front is not "
                      "Pareto-consistent");
        } else {
          warning(profile_nodes[j], key,
                  "profile '" + f.profiles[j].name + "' has the same objectives and MS bound as '" +
                      f.profiles[i].name + "'");
        }
        break;
      }
    }
  }

  std::string file_;
  const PipelineInfo* pipeline_;
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace

LoadResult parse_profile_text(std::string_view text, const std::string& file_name,
                              const PipelineInfo* pipeline) {
  return Parser(file_name, pipeline).run(text);
}

}  // namespace slamadapt::profiles
