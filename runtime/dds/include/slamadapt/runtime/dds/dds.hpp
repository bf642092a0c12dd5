// DDS configuration shared by every DDS part of slamadapt (bridge, frame source, echo).
//
// slamadapt talks DDS through Cyclone DDS 0.10's C API; nothing of it shows in these headers. Topic
// and type names follow ROS 2 (rmw_cyclonedds) conventions, so a ROS 2 node subscribes directly:
//   rt/<ns>/slamadapt/state      slamadapt_msgs::msg::dds_::State_            (see docs/dds.md)
// with `<ns>` empty giving rt/slamadapt/state. Every participant is created on an explicit domain
// id (never DDS_DOMAIN_DEFAULT, which can follow another domain already open in the process), with
// the Cyclone XML configuration named here or, when none is named, the one in CYCLONEDDS_URI.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace slamadapt::runtime {

/// Thrown at set-up time when a DDS call fails; the message names the call and Cyclone's reason
/// (dds_strretcode), e.g. "dds_create_topic(rt/slamadapt/state): Bad parameter".
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// DDS Security (OMG DDS Security 1.1 builtin plugins). All paths are plain file paths; the files
/// are made by scripts/make-dds-security.sh and described in docs/dds-security.md. Security is on
/// when `identity_ca` is set; then every other path must be set too.
struct DdsSecurityOptions {
  std::string identity_ca;           ///< CA certificate (PEM) that signs identity certificates
  std::string identity_certificate;  ///< this participant's certificate (PEM)
  std::string private_key;           ///< this participant's private key (PEM)
  std::string permissions_ca;        ///< CA certificate (PEM) that signed governance and permissions
  std::string governance;            ///< governance document signed with openssl smime (.p7s)
  std::string permissions;           ///< permissions document signed with openssl smime (.p7s)
  /// Folder with libdds_security_{auth,ac,crypto}.so. Empty: found next to libddsc (Debian puts
  /// them in <libdir>/libddsc0debian/), else left to the dynamic loader's search path.
  std::string plugin_dir;

  [[nodiscard]] bool enabled() const { return !identity_ca.empty(); }
  /// Throws std::invalid_argument naming the first missing or unreadable file.
  void validate() const;
};

/// Where and how a participant joins DDS. Defaults give domain 0, topics rt/slamadapt/..., and
/// CYCLONEDDS_URI's configuration.
struct DdsOptions {
  /// DDS domain id, 0..232 (the RTPS port mapping's limit). Always explicit.
  int domain_id = 0;
  /// Topic namespace: topics are rt/<ns>/slamadapt/<leaf>. Empty or one or more ROS 2 name tokens
  /// separated by '/' ([A-Za-z_][A-Za-z0-9_]*), no leading or trailing '/'.
  std::string ns;
  /// Cyclone XML configuration file. Empty: use `config_xml`, else CYCLONEDDS_URI (or Cyclone's
  /// defaults). The first participant of a domain in a process fixes its configuration.
  std::string config_file;
  /// Cyclone XML configuration text (used when `config_file` is empty).
  std::string config_xml;
  DdsSecurityOptions security;

  /// Throws std::invalid_argument with "dds.<field>: <rule>".
  void validate() const;
  /// "rt/<ns>/slamadapt/<leaf>" (or "rt/slamadapt/<leaf>" without namespace).
  [[nodiscard]] std::string topic(std::string_view leaf) const;
};

/// Topic leaves under rt/<ns>/slamadapt/.
namespace dds_topics {
inline constexpr std::string_view kState = "state";
inline constexpr std::string_view kEvents = "events";
inline constexpr std::string_view kDecisions = "decisions";
inline constexpr std::string_view kCommands = "commands";
inline constexpr std::string_view kKeptColour = "kept/image_color";
inline constexpr std::string_view kKeptDepth = "kept/image_depth";
inline constexpr std::string_view kPose = "pose";
inline constexpr std::string_view kOdom = "odom";
/// tf2's topic: one per ROS 2 graph, not under the namespace.
inline constexpr std::string_view kTf = "rt/tf";
}  // namespace dds_topics

/// The Cyclone XML configuration that keeps all traffic on loopback: interface lo, no multicast,
/// unicast discovery to 127.0.0.1 with automatic participant indices up to `max_participants`,
/// shared memory off (with it, transient-local late joiners receive nothing in Cyclone 0.10).
[[nodiscard]] std::string dds_loopback_config_xml(int max_participants = 60);

}  // namespace slamadapt::runtime
