// The profile file parser's entry (parse_profile_text): the UTF-8 and YAML checks, the root
// mapping, the diagnostics, and the checks across sections (objectives present, Pareto front).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "profile_parser.hpp"
#include "profile_yaml.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles {
namespace detail {

LoadResult ProfileParser::run(std::string_view text) {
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
    // Every document, so that a second one (after "---") is refused, not silently ignored.
    const std::vector<YAML::Node> documents = YAML::LoadAll(std::string(text));
    if (documents.size() > 1) {
      add(Severity::kError, documents[1].Mark(), "",
          "the file holds " + std::to_string(documents.size()) +
              " YAML documents; a profile file is one (the second starts here)");
      return finish(std::move(result), std::nullopt);
    }
    if (!documents.empty()) root = documents.front();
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

// Marks are 0-based; yaml-cpp uses -1 for "no position".
void ProfileParser::add(Severity severity,
                        const YAML::Mark& mark,
                        const std::string& key,
                        std::string message) {
  Diagnostic d;
  d.severity = severity;
  d.file = file_;
  d.line = mark.line >= 0 ? mark.line + 1 : 0;
  d.column = mark.column >= 0 ? mark.column + 1 : 0;
  d.key = key;
  d.message = std::move(message);
  diagnostics_.push_back(std::move(d));
}

void ProfileParser::error(const YAML::Node& node, const std::string& key, std::string message) {
  add(Severity::kError, node.IsDefined() ? node.Mark() : YAML::Mark::null_mark(), key,
      std::move(message));
}

void ProfileParser::warning(const YAML::Node& node, const std::string& key, std::string message) {
  add(Severity::kWarning, node.IsDefined() ? node.Mark() : YAML::Mark::null_mark(), key,
      std::move(message));
}

LoadResult ProfileParser::finish(LoadResult result, std::optional<ProfileFile> file) {
  std::stable_sort(diagnostics_.begin(), diagnostics_.end(),
                   [](const Diagnostic& a, const Diagnostic& b) {
                     return std::make_pair(a.line, a.column) < std::make_pair(b.line, b.column);
                   });
  result.diagnostics = std::move(diagnostics_);
  if (result.error_count() == 0 && file) result.file = std::move(file);
  return result;
}

void ProfileParser::parse_root(const YAML::Node& root, ProfileFile& out) {
  if (!root.IsDefined() || root.IsNull()) {
    error(root, "", "the file is empty (expected a mapping starting with 'format: " +
                        std::string(kProfileFormat) + "')");
    return;
  }
  std::vector<std::pair<std::string, YAML::Node>> fields;
  if (!read_map(root, "",
                {"format", "pipeline", "provenance", "camera", "difficulty", "divergence", "run",
                 "objectives", "profiles"},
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
  if (const YAML::Node* f = field(fields, "camera")) parse_camera(*f, out.camera);
  if (const YAML::Node* f = field(fields, "difficulty")) parse_difficulty(*f, out.difficulty);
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

std::optional<double> ProfileParser::metric_value(const Metrics& m, const std::string& name) {
  if (name == "ate_m") return m.ate_m;
  if (name == "time_per_frame_ms") return m.time_per_frame_ms;
  if (name == "memory_mb") return m.memory_mb;
  if (name == "energy_j_per_frame") return m.energy_j_per_frame;
  if (name == "rpe_m") return m.rpe_m;
  if (const auto it = m.extra.find(name); it != m.extra.end()) return it->second;
  return std::nullopt;
}

void ProfileParser::check_objectives(const ProfileFile& f,
                                     const std::vector<YAML::Node>& objective_nodes,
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
void ProfileParser::check_front(const ProfileFile& f,
                                const std::vector<YAML::Node>& profile_nodes) {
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

}  // namespace detail

LoadResult parse_profile_text(std::string_view text, const std::string& file_name,
                              const PipelineInfo* pipeline) {
  return detail::ProfileParser(file_name, pipeline).run(text);
}

}  // namespace slamadapt::profiles
