// The shared DDS options (see dds_options.hpp).
#include "dds_options.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "number_option.hpp"

namespace slamadapt::cli {

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", s);
  return text;
}

int ros_domain_id_from_env() {
  const char* v = std::getenv("ROS_DOMAIN_ID");
  if (v == nullptr || *v == '\0') return 0;
  int id = -1;
  const char* end = v + std::strlen(v);
  const auto [ptr, ec] = std::from_chars(v, end, id);
  if (ec != std::errc() || ptr != end || id < 0 || id > 232) {
    throw std::invalid_argument(std::string("ROS_DOMAIN_ID='") + v +
                                "': must be an integer in 0..232 (or unset for domain 0)");
  }
  return id;
}

runtime::DdsOptions DdsCliOptions::resolve() const {
  runtime::DdsOptions o;
  o.domain_id = domain >= 0 ? domain : ros_domain_id_from_env();
  o.ns = ns;
  o.config_file = config;
  if (!security_dir.empty()) {
    const std::filesystem::path d(security_dir);
    if (!std::filesystem::is_directory(d)) {
      throw std::invalid_argument("--dds-security '" + security_dir +
                                  "': not a folder (make one with scripts/make-dds-security.sh)");
    }
    auto& s = o.security;
    s.identity_ca = (d / "identity_ca.pem").string();
    s.identity_certificate = (d / (identity + ".pem")).string();
    s.private_key = (d / (identity + ".key")).string();
    s.permissions_ca = (d / "permissions_ca.pem").string();
    s.governance = (d / "governance.p7s").string();
    s.permissions = (d / (identity + "_permissions.p7s")).string();
  }
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (from --domain/--ns/--dds-config/" +
                                "--dds-security/--dds-identity or ROS_DOMAIN_ID)");
  }
  return o;
}

std::string DdsCliOptions::describe() const {
  std::string d = "domain ";
  if (domain >= 0) {
    d.append(std::to_string(domain));
  } else {
    const char* env = std::getenv("ROS_DOMAIN_ID");
    d.append(std::to_string(ros_domain_id_from_env()));
    d.append(env != nullptr && *env != '\0' ? " (ROS_DOMAIN_ID)" : " (default)");
  }
  runtime::DdsOptions o;
  o.ns = ns;
  d.append(", topics ");
  d.append(o.topic("..."));
  if (!security_dir.empty()) d.append(", security as '").append(identity).append("'");
  return d;
}

void add_dds_options(CLI::App* cmd, DdsCliOptions& options, bool with_switch,
                     const std::string& default_identity) {
  options.identity = default_identity;
  if (with_switch) {
    cmd->add_flag("--dds", options.dds,
                  "Talk DDS (state, events, decisions, pose out; battery in; commands with "
                  "--dds-commands) on the domain of --domain, else ROS_DOMAIN_ID, else 0");
  }
  add_number(cmd, "--domain,--dds-domain", options.domain, NumberRule::integer_in(0, 232),
             std::string("DDS domain id 0..232, decimal as ROS_DOMAIN_ID") +
                 (with_switch ? " (implies --dds)" : ""))
      ->default_str("ROS_DOMAIN_ID, else 0");
  cmd->add_option("--ns,--dds-ns", options.ns,
                  "DDS topic namespace: topics rt/<ns>/slamadapt/... (default: none)");
  cmd->add_option("--dds-config", options.config,
                  "Cyclone DDS XML configuration file (default: CYCLONEDDS_URI, else Cyclone's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--dds-security", options.security_dir,
                  "DDS Security: folder made by scripts/make-dds-security.sh (default: off)");
  cmd->add_option("--dds-identity", options.identity,
                  "DDS Security identity in that folder: NAME.pem, NAME.key, NAME_permissions.p7s")
      ->capture_default_str();
}

}  // namespace slamadapt::cli
