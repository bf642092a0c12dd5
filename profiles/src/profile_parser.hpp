// The profile file parser (internal to profiles/src), shared by profile_parser.cpp (entry, root,
// checks across sections), profile_parser_read.cpp and profile_parser_sections.cpp.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "profile_yaml.hpp"
#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles::detail {

/// Walks the YAML tree once, collecting every problem as a Diagnostic with the node's Mark
/// (line/column) and the key path, and builds the ProfileFile alongside; the result holds the file
/// only when no error was found. Maps are read by iterating their pairs (not by lookup), so that
/// duplicate keys and unknown keys are seen. One parser per text.
class ProfileParser {
 public:
  ProfileParser(std::string file, const PipelineInfo* pipeline)
      : file_(std::move(file)), pipeline_(pipeline) {}

  LoadResult run(std::string_view text);

 private:
  using Severity = Diagnostic::Severity;

  // Diagnostics (profile_parser.cpp).
  void add(Severity severity, const YAML::Mark& mark, const std::string& key, std::string message);
  void error(const YAML::Node& node, const std::string& key, std::string message);
  void warning(const YAML::Node& node, const std::string& key, std::string message);
  LoadResult finish(LoadResult result, std::optional<ProfileFile> file);

  // Reading helpers (profile_parser_read.cpp).
  static std::string join(const std::string& parent, const std::string& key);
  bool read_map(const YAML::Node& node, const std::string& path,
                const std::vector<std::string>& allowed,
                std::vector<std::pair<std::string, YAML::Node>>& fields,
                Severity unknown_severity = Severity::kError);
  static const YAML::Node* field(const std::vector<std::pair<std::string, YAML::Node>>& fields,
                                 const std::string& name);
  const YAML::Node* require(const std::vector<std::pair<std::string, YAML::Node>>& fields,
                            const YAML::Node& parent, const std::string& path,
                            const std::string& name);
  bool read_string(const YAML::Node& node, const std::string& path, std::string& out,
                   bool allow_empty = false);
  bool read_number(const YAML::Node& node, const std::string& path, double& out,
                   const std::function<const char*(double)>& rule);
  // Range rules for read_number: "" when `v` is allowed, else what the value must be.
  static const char* non_negative(double v);
  static const char* positive(double v);
  static const char* finite(double v);
  static const char* unit_interval(double v);

  // The root and the checks across sections (profile_parser.cpp).
  void parse_root(const YAML::Node& root, ProfileFile& out);
  static std::optional<double> metric_value(const Metrics& m, const std::string& name);
  void check_objectives(const ProfileFile& f, const std::vector<YAML::Node>& objective_nodes,
                        const std::vector<YAML::Node>& profile_nodes);
  void check_front(const ProfileFile& f, const std::vector<YAML::Node>& profile_nodes);

  // Section parsers (profile_parser_sections.cpp).
  void parse_provenance(const YAML::Node& node, Provenance& out);
  void parse_run(const YAML::Node& node, RunSettings& out);
  void parse_camera(const YAML::Node& node, CameraInfo& out);
  void parse_difficulty(const YAML::Node& node, DifficultyInfo& out);
  void parse_divergence(const YAML::Node& node, DivergenceInfo& out);
  void parse_objectives(const YAML::Node& node, std::vector<std::string>& out,
                        std::vector<YAML::Node>& nodes);
  void parse_profiles(const YAML::Node& node, std::vector<Profile>& out,
                      std::vector<YAML::Node>& nodes);
  bool parse_profile(const YAML::Node& node, const std::string& path, Profile& p);
  void parse_metrics(const YAML::Node& node, const std::string& path, Metrics& m);
  void parse_params(const YAML::Node& node, const std::string& path, slam::ParamSet& out);
  void check_param(const slam::ParamDescription& d, const YAML::Node& node, const Scalar& s,
                   const std::string& key, slam::ParamSet& out);

  std::string file_;
  const PipelineInfo* pipeline_;
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace slamadapt::profiles::detail
