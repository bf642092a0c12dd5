// The DDS options of every sub-command that talks DDS (run, echo, cmd): one grammar.
//
//   --dds                  turn DDS on (run; echo and cmd always talk DDS)
//   --domain N             domain id 0..232, implies --dds; default: env ROS_DOMAIN_ID, else 0
//   --ns NS                topic namespace: rt/<ns>/slamadapt/...
//   --dds-config FILE      Cyclone DDS XML configuration (default: CYCLONEDDS_URI)
//   --dds-security DIR     DDS Security with the files of scripts/make-dds-security.sh in DIR,
//   --dds-identity NAME      as identity NAME (DIR/NAME.pem, NAME.key, NAME_permissions.p7s)
//
// `--dds-domain` and `--dds-ns` are documented aliases of `--domain` and `--ns` (older spellings).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "slamadapt/runtime/dds/dds.hpp"

namespace slamadapt::cli {

struct DdsCliOptions {
  bool dds = false;       ///< --dds given
  int domain = -1;        ///< --domain N; < 0: not given
  std::string ns;
  std::string config;
  std::string security_dir;
  std::string identity;   ///< set by add_dds_options to the sub-command's default identity

  /// DDS is on: --dds, --domain or --dds-security was given.
  [[nodiscard]] bool enabled() const { return dds || domain >= 0 || !security_dir.empty(); }
  /// The options in effect: the domain from --domain, else ROS_DOMAIN_ID, else 0; the security
  /// files of --dds-security. Throws std::invalid_argument naming the option or variable.
  [[nodiscard]] runtime::DdsOptions resolve() const;
  /// "domain 7 (ROS_DOMAIN_ID), topics rt/robot1/slamadapt/..." for messages.
  [[nodiscard]] std::string describe() const;
};

/// Adds the options above to `cmd`. `with_switch`: also --dds (for run, where DDS is optional).
/// `default_identity` is the --dds-identity default (run: runtime, cmd: controller, echo: monitor).
void add_dds_options(CLI::App* cmd, DdsCliOptions& options, bool with_switch,
                     const std::string& default_identity);

/// "2.5 s" (shortest form) for messages.
[[nodiscard]] std::string seconds_text(double s);

/// ROS_DOMAIN_ID from the environment; 0 when unset or empty. Throws std::invalid_argument when it
/// is not an integer in 0..232.
[[nodiscard]] int ros_domain_id_from_env();

}  // namespace slamadapt::cli
