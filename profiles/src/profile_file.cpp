// Profile files around the parser: reports of diagnostics, loading from disk, writing, and the
// cost of switching between two profiles' parameters. The parser is in profile_parser*.cpp, the
// YAML scalar rules both sides share in profile_yaml.cpp (yaml-cpp stays in profiles/src).
#include "slamadapt/profiles/profile_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include "profile_yaml.hpp"
#include "slamadapt/base/input_file.hpp"

namespace slamadapt::profiles {
namespace {

using detail::format_double;

void emit_value(YAML::Emitter& out, const slam::ParamValue& value) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          out << (v ? "true" : "false");
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          out << std::to_string(v);
        } else if constexpr (std::is_same_v<T, double>) {
          out << format_double(v);
        } else {
          out << YAML::DoubleQuoted << v;
        }
      },
      value);
}

void emit_provenance(YAML::Emitter& out, const Provenance& provenance) {
  out << YAML::Key << "provenance" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "dataset" << YAML::Value << YAML::DoubleQuoted << provenance.dataset;
  out << YAML::Key << "method" << YAML::Value << YAML::DoubleQuoted << provenance.method;
  out << YAML::Key << "date" << YAML::Value << YAML::DoubleQuoted << provenance.date;
  out << YAML::Key << "command" << YAML::Value << YAML::DoubleQuoted << provenance.command;
  if (!provenance.energy_source.empty()) {
    out << YAML::Key << "energy_source" << YAML::Value << YAML::DoubleQuoted
        << provenance.energy_source;
  }
  out << YAML::EndMap;
}

// The divergence: section; called only when `dv` is not empty.
void emit_divergence(YAML::Emitter& out, const DivergenceInfo& dv) {
  out << YAML::Key << "divergence" << YAML::Value << YAML::BeginMap;
  auto text = [&](const char* key, const std::string& value) {
    if (!value.empty()) out << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << value;
  };
  text("intensity", dv.intensity);
  text("depth", dv.depth);
  text("stride", dv.stride);
  text("statistic", dv.statistic);
  if (dv.window_frames) out << YAML::Key << "window_frames" << YAML::Value << *dv.window_frames;
  if (dv.quantile) out << YAML::Key << "quantile" << YAML::Value << format_double(*dv.quantile);
  if (dv.bound_window_s || dv.bound_quantile) {
    out << YAML::Key << "bound" << YAML::Value << YAML::Flow << YAML::BeginMap;
    if (dv.bound_window_s) {
      out << YAML::Key << "window_s" << YAML::Value << format_double(*dv.bound_window_s);
    }
    if (dv.bound_quantile) {
      out << YAML::Key << "quantile" << YAML::Value << format_double(*dv.bound_quantile);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

void emit_camera(YAML::Emitter& out, const CameraInfo& c) {
  out << YAML::Key << "camera" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << c.width;
  out << YAML::Key << "height" << YAML::Value << c.height;
  out << YAML::Key << "fx" << YAML::Value << format_double(c.fx);
  out << YAML::Key << "fy" << YAML::Value << format_double(c.fy);
  out << YAML::Key << "cx" << YAML::Value << format_double(c.cx);
  out << YAML::Key << "cy" << YAML::Value << format_double(c.cy);
  out << YAML::EndMap;
}

void emit_difficulty(YAML::Emitter& out, const DifficultyInfo& d) {
  out << YAML::Key << "difficulty" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "frames" << YAML::Value << d.frames;
  for (const auto& [name, r] : {std::pair{"intensity", d.intensity}, std::pair{"depth", d.depth}}) {
    out << YAML::Key << name << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "p50" << YAML::Value << format_double(r.p50);
    out << YAML::Key << "p95" << YAML::Value << format_double(r.p95);
    out << YAML::Key << "max" << YAML::Value << format_double(r.max);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

// The run: section; called only when `sw` is not empty.
void emit_run(YAML::Emitter& out, const RunSettings& sw) {
  out << YAML::Key << "run" << YAML::Value << YAML::Flow << YAML::BeginMap;
  if (!sw.gate.empty()) out << YAML::Key << "gate" << YAML::Value << YAML::DoubleQuoted << sw.gate;
  if (!sw.switch_cost.empty()) {
    out << YAML::Key << "switch_cost" << YAML::Value << YAML::DoubleQuoted << sw.switch_cost;
  }
  if (sw.down_margin) {
    out << YAML::Key << "down_margin" << YAML::Value << format_double(*sw.down_margin);
  }
  if (sw.down_dwell_s) {
    out << YAML::Key << "down_dwell_s" << YAML::Value << format_double(*sw.down_dwell_s);
  }
  out << YAML::EndMap;
}

void emit_metrics(YAML::Emitter& out, const Metrics& m) {
  out << YAML::Key << "metrics" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "ate_m" << YAML::Value << format_double(m.ate_m);
  out << YAML::Key << "time_per_frame_ms" << YAML::Value << format_double(m.time_per_frame_ms);
  if (m.memory_mb) out << YAML::Key << "memory_mb" << YAML::Value << format_double(*m.memory_mb);
  if (m.energy_j_per_frame) {
    out << YAML::Key << "energy_j_per_frame" << YAML::Value << format_double(*m.energy_j_per_frame);
  }
  if (m.rpe_m) out << YAML::Key << "rpe_m" << YAML::Value << format_double(*m.rpe_m);
  for (const auto& [name, value] : m.extra) {
    out << YAML::Key << name << YAML::Value << format_double(value);
  }
  out << YAML::EndMap;
}

// One entry of the profiles: list.
void emit_profile(YAML::Emitter& out, const Profile& p) {
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << YAML::DoubleQuoted << p.name;
  out << YAML::Key << "params" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, value] : p.params) {
    out << YAML::Key << name << YAML::Value;
    emit_value(out, value);
  }
  out << YAML::EndMap;
  if (p.keep_fraction) {
    out << YAML::Key << "keep_fraction" << YAML::Value << format_double(*p.keep_fraction);
  }
  out << YAML::Key << "ms_bound" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "intensity" << YAML::Value << format_double(p.ms_bound.intensity);
  out << YAML::Key << "depth" << YAML::Value << format_double(p.ms_bound.depth);
  out << YAML::EndMap;
  emit_metrics(out, p.metrics);
  out << YAML::EndMap;
}

}  // namespace

std::string Diagnostic::to_string() const {
  std::ostringstream out;
  out << file;
  if (line > 0) out << ':' << line;
  if (column > 0) out << ':' << column;
  out << ": " << (severity == Severity::kError ? "error" : "warning") << ": ";
  if (!key.empty()) out << key << ": ";
  out << message;
  return out.str();
}

std::size_t LoadResult::error_count() const {
  return static_cast<std::size_t>(std::count_if(
      diagnostics.begin(), diagnostics.end(),
      [](const Diagnostic& d) { return d.severity == Diagnostic::Severity::kError; }));
}

std::size_t LoadResult::warning_count() const { return diagnostics.size() - error_count(); }

std::string LoadResult::report() const {
  std::string text;
  for (const auto& d : diagnostics) text += d.to_string() + "\n";
  return text;
}

LoadResult load_profile_file(const std::string& path, const PipelineInfo* pipeline) {
  std::string text;
  if (const std::string why = read_input_file(path, kMaxProfileFileBytes, text); !why.empty()) {
    LoadResult result;
    Diagnostic d;
    d.file = path;
    d.message = "cannot open the profile file: it " + why;
    if (why.rfind("has more than", 0) == 0) {
      d.message = "a profile file may have at most " + std::to_string(kMaxProfileFileBytes) +
                  " bytes and " + std::to_string(kMaxProfiles) +
                  " profiles (a Pareto front, not a table of DSE samples): it " + why;
    }
    result.diagnostics.push_back(d);
    return result;
  }
  return parse_profile_text(text, path, pipeline);
}

ProfileFile load_profile_file_or_throw(const std::string& path, const PipelineInfo* pipeline,
                                       std::vector<Diagnostic>* warnings) {
  LoadResult result = load_profile_file(path, pipeline);
  if (!result.ok()) {
    std::string what = path + ": " + std::to_string(result.error_count()) +
                       " error(s) in profile file:\n" + result.report();
    throw ProfileFileError(what, std::move(result.diagnostics));
  }
  if (warnings != nullptr) *warnings = result.diagnostics;
  return std::move(*result.file);
}

std::string write_profile_text(const ProfileFile& file) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << std::string(kProfileFormat);
  out << YAML::Key << "pipeline" << YAML::Value << YAML::DoubleQuoted << file.pipeline;
  emit_provenance(out, file.provenance);
  if (!file.camera.empty()) emit_camera(out, file.camera);
  if (!file.difficulty.empty()) emit_difficulty(out, file.difficulty);
  if (!file.divergence.empty()) emit_divergence(out, file.divergence);
  if (!file.run.empty()) emit_run(out, file.run);
  out << YAML::Key << "objectives" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const auto& o : file.objectives) out << YAML::DoubleQuoted << o;
  out << YAML::EndSeq;
  out << YAML::Key << "profiles" << YAML::Value << YAML::BeginSeq;
  for (const Profile& p : file.profiles) emit_profile(out, p);
  out << YAML::EndSeq;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

bool DivergenceInfo::window_bounds() const {
  return policies::parse_divergence_statistic(statistic).has_value();
}

std::optional<policies::StatisticSpec> DivergenceInfo::statistic_spec() const {
  const auto kind = policies::parse_divergence_statistic(statistic);
  if (!kind) return std::nullopt;
  policies::StatisticSpec spec;
  spec.statistic = *kind;
  if (window_frames) spec.window_frames = *window_frames;
  if (quantile) spec.quantile = *quantile;
  return spec;
}

DivergenceInfo DivergenceInfo::for_window_bounds(std::string intensity, std::string depth,
                                                 policies::DivergenceStride stride,
                                                 const policies::StatisticSpec& spec) {
  DivergenceInfo info;
  info.intensity = std::move(intensity);
  info.depth = std::move(depth);
  info.stride = policies::to_string(stride);
  info.statistic = policies::to_string(spec.statistic);
  if (spec.statistic == policies::DivergenceStatistic::kWindowQuantile) {
    info.window_frames = spec.window_frames;
    info.quantile = spec.quantile;
  }
  return info;
}

std::string DivergenceInfo::describe() const {
  std::string s = (intensity.empty() ? "?" : intensity);
  s.append("/").append(depth.empty() ? "?" : depth);
  if (const auto spec = statistic_spec()) {
    s.append(", stride ").append(stride.empty() ? "?" : stride);
    s.append(", statistic ").append(spec->name());
  } else {
    s.append(", whole-stream ").append(statistic.empty() ? "?" : statistic);
  }
  return s;
}

std::string RunDivergence::describe() const {
  std::string s = intensity;
  s.append("/").append(depth).append(", stride ").append(policies::to_string(stride));
  s.append(", statistic ").append(statistic.name());
  return s;
}

std::string divergence_mismatch(const DivergenceInfo& file, const RunDivergence& run,
                                const std::string& file_name) {
  if (file.empty()) return "";
  std::vector<std::string> what;
  if (!file.intensity.empty() && file.intensity != run.intensity) what.emplace_back("measure");
  else if (!file.depth.empty() && file.depth != run.depth) what.emplace_back("measure");
  if (const auto spec = file.statistic_spec()) {
    if (file.stride != policies::to_string(run.stride)) what.emplace_back("stride");
    if (!spec->same_as(run.statistic)) what.emplace_back("statistic");
  }
  if (what.empty()) return "";
  std::string differs;
  for (const std::string& w : what) differs.append(differs.empty() ? "" : ", ").append(w);
  std::string message = file_name;
  message.append(": the bounds were measured as ").append(file.describe());
  message.append("; this run compares ").append(run.describe()).append(" (").append(differs);
  message.append(" differ); bounds and run must use the same measure, stride and statistic");
  return message;
}

void write_profile_file(const std::string& path, const ProfileFile& file) {
  const std::string text = write_profile_text(file);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << text;
  out.flush();
  if (!out) throw std::runtime_error(path + ": write failed");
}

slam::ApplyMode switch_cost(const slam::ParamSet& from, const slam::ParamSet& to,
                            const std::vector<slam::ParamDescription>& params) {
  slam::ApplyMode cost = slam::ApplyMode::kLive;
  auto worse = [&](slam::ApplyMode m) {
    if (static_cast<int>(m) > static_cast<int>(cost)) cost = m;
  };
  std::set<std::string> names;
  for (const auto& [k, v] : from) names.insert(k);
  for (const auto& [k, v] : to) names.insert(k);
  for (const std::string& name : names) {
    const auto d = std::find_if(params.begin(), params.end(),
                                [&](const slam::ParamDescription& p) { return p.name == name; });
    if (d == params.end()) {
      worse(slam::ApplyMode::kReinit);
      continue;
    }
    const auto a = from.find(name);
    const auto b = to.find(name);
    const slam::ParamValue& va = a != from.end() ? a->second : d->default_value;
    const slam::ParamValue& vb = b != to.end() ? b->second : d->default_value;
    if (va != vb) worse(d->apply);
  }
  return cost;
}

std::string CameraInfo::describe() const {
  return std::to_string(width) + "x" + std::to_string(height) + " fx " + format_double(fx) +
         " fy " + format_double(fy) + " cx " + format_double(cx) + " cy " + format_double(cy);
}

std::string camera_mismatch(const CameraInfo& file, const CameraInfo& source,
                            const std::string& file_name) {
  if (file.empty()) return file_name + ": does not say which camera its profiles were measured with";
  const auto near = [](double a, double b, double scale) {
    return std::abs(a - b) <= kCameraTolerance * scale;
  };
  const bool same = file.width == source.width && file.height == source.height &&
                    near(file.fx, source.fx, file.fx) && near(file.fy, source.fy, file.fy) &&
                    near(file.cx, source.cx, file.width) && near(file.cy, source.cy, file.height);
  if (same) return {};
  return file_name + ": its profiles were measured with camera " + file.describe() +
         ", this source is " + source.describe() + " (beyond 2 %)";
}

}  // namespace slamadapt::profiles
