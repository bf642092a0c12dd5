// The C++ layer over Cyclone's C API (see dds_core.hpp) and DdsOptions.
#include "dds_core.hpp"

#include <dds/security/dds_security_api_defs.h>
#include <dlfcn.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>

namespace slamadapt::runtime {

namespace {

bool is_name_token(std::string_view t) {
  if (t.empty()) return false;
  const auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (!alpha(t.front())) return false;
  for (const char c : t) {
    if (!alpha(c) && !(c >= '0' && c <= '9')) return false;
  }
  return true;
}

void require_readable(const std::string& path, const char* field) {
  if (path.empty()) {
    throw std::invalid_argument(std::string("dds.security.") + field +
                                ": must be set when security is enabled (identity_ca is set)");
  }
  std::ifstream in(path);
  if (!in) {
    throw std::invalid_argument(std::string("dds.security.") + field + ": cannot read '" + path +
                                "'");
  }
}

}  // namespace

void DdsSecurityOptions::validate() const {
  if (!enabled()) return;
  require_readable(identity_ca, "identity_ca");
  require_readable(identity_certificate, "identity_certificate");
  require_readable(private_key, "private_key");
  require_readable(permissions_ca, "permissions_ca");
  require_readable(governance, "governance");
  require_readable(permissions, "permissions");
  if (!plugin_dir.empty() && !std::filesystem::is_directory(plugin_dir)) {
    throw std::invalid_argument("dds.security.plugin_dir: '" + plugin_dir + "' is not a folder");
  }
}

void DdsOptions::validate() const {
  if (domain_id < 0 || domain_id > 232) {
    throw std::invalid_argument("dds.domain_id: must be in 0..232, got " +
                                std::to_string(domain_id));
  }
  if (!ns.empty()) {
    std::string_view rest = ns;
    while (true) {
      const auto slash = rest.find('/');
      const std::string_view token = rest.substr(0, slash);
      if (!is_name_token(token)) {
        throw std::invalid_argument("dds.ns: '" + ns +
                                    "' must be ROS 2 name tokens ([A-Za-z_][A-Za-z0-9_]*) "
                                    "separated by '/', without leading or trailing '/'");
      }
      if (slash == std::string_view::npos) break;
      rest = rest.substr(slash + 1);
    }
  }
  if (!config_file.empty() && !std::filesystem::is_regular_file(config_file)) {
    throw std::invalid_argument("dds.config_file: '" + config_file + "' is not a readable file");
  }
  security.validate();
}

std::string DdsOptions::topic(std::string_view leaf) const {
  std::string t = "rt/";
  if (!ns.empty()) t += ns + "/";
  t += "slamadapt/";
  t += leaf;
  return t;
}

std::string dds_loopback_config_xml(int max_participants) {
  return "<CycloneDDS><Domain Id=\"any\">"
         "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General>"
         "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>" +
         std::to_string(max_participants) +
         "</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
         "<SharedMemory><Enable>false</Enable></SharedMemory>"
         "</Domain></CycloneDDS>";
}

namespace dds_detail {

dds_return_t check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw DdsError(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

Entity make_entity(dds_entity_t result, std::string_view what) {
  check(result, what);
  return Entity(result);
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw DdsError("dds_create_qos: out of memory");
}
Qos::~Qos() { dds_delete_qos(qos_); }
Qos& Qos::reliable(dds_duration_t max_blocking) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, max_blocking);
  return *this;
}
Qos& Qos::best_effort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::transient_local() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::volatile_durability() {
  dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::keep_last(int depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::keep_all() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::durability_service_keep_last(int depth) {
  dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::property(const std::string& name, const std::string& value) {
  dds_qset_prop(qos_, name.c_str(), value.c_str());
  return *this;
}

void set_state_qos(Qos& q) {
  q.reliable().transient_local().keep_last(1).durability_service_keep_last(1);
}
void set_events_qos(Qos& q, int depth) {
  q.reliable(DDS_MSECS(200)).transient_local().keep_last(depth).durability_service_keep_last(depth);
}
void set_decisions_qos(Qos& q, int depth) { q.best_effort().volatile_durability().keep_last(depth); }
// Keep-all: a burst of commands is never overwritten in the reader's history before the bridge
// takes it (with keep-last 32, 2,904 of a 3,000-command burst vanished unanswered); a reliable
// writer waits for room instead (History is not a matched policy, so keep-last senders still match).
void set_commands_qos(Qos& q) { q.reliable(DDS_SECS(2)).volatile_durability().keep_all(); }
void set_pose_qos(Qos& q) { q.best_effort().volatile_durability().keep_last(5); }
void set_tf_qos(Qos& q) { q.reliable().volatile_durability().keep_last(100); }
void set_sensor_reader_qos(Qos& q, int depth) {
  q.best_effort().volatile_durability().keep_last(depth);
}

namespace {

/// The process's domain entities by id. A domain entity owns every participant in it, so it must
/// outlive them all: participants hold a shared_ptr to the registry's entry.
struct DomainEntry {
  dds_entity_t domain = 0;  ///< 0 when the domain came from CYCLONEDDS_URI (no entity of ours)
  ~DomainEntry() {
    if (domain > 0) dds_delete(domain);
  }
};

std::shared_ptr<void> acquire_domain(const DdsOptions& options) {
  static std::mutex mutex;
  static std::map<int, std::weak_ptr<DomainEntry>> domains;
  const std::lock_guard lock(mutex);
  auto& slot = domains[options.domain_id];
  if (auto existing = slot.lock()) return existing;
  auto entry = std::make_shared<DomainEntry>();
  std::string config;
  if (!options.config_file.empty()) {
    config = "file://" + std::filesystem::absolute(options.config_file).string();
  } else {
    config = options.config_xml;
  }
  if (!config.empty()) {
    const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(options.domain_id),
                                             config.c_str());
    // PRECONDITION_NOT_MET: a participant outside this registry already opened the domain (its
    // configuration stays in force); anything else is a bad configuration.
    if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {
      check(d, "dds_create_domain(" + std::to_string(options.domain_id) + ", " +
                   (options.config_file.empty() ? std::string("<config_xml>")
                                                : options.config_file) +
                   ")");
    }
    if (d > 0) entry->domain = d;
  }
  slot = entry;
  return entry;
}

std::string plugin_folder(const DdsSecurityOptions& s) {
  if (!s.plugin_dir.empty()) return s.plugin_dir;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&dds_create_participant), &info) != 0 &&
      info.dli_fname != nullptr) {
    const auto lib_dir = std::filesystem::path(info.dli_fname).parent_path();
    for (const auto& candidate : {lib_dir / "libddsc0debian", lib_dir}) {
      if (std::filesystem::exists(candidate / "libdds_security_auth.so")) return candidate.string();
    }
  }
  return {};
}

void add_security(Qos& q, const DdsSecurityOptions& s) {
  const auto file = [](const std::string& p) {
    return "file:" + std::filesystem::absolute(p).string();
  };
  const std::string dir = plugin_folder(s);
  const auto lib = [&dir](const char* name) {
    return dir.empty() ? std::string(name) : dir + "/lib" + name + ".so";
  };
  q.property(DDS_SEC_PROP_AUTH_LIBRARY_PATH, lib("dds_security_auth"))
      .property(DDS_SEC_PROP_AUTH_LIBRARY_INIT, "init_authentication")
      .property(DDS_SEC_PROP_AUTH_LIBRARY_FINALIZE, "finalize_authentication")
      .property(DDS_SEC_PROP_CRYPTO_LIBRARY_PATH, lib("dds_security_crypto"))
      .property(DDS_SEC_PROP_CRYPTO_LIBRARY_INIT, "init_crypto")
      .property(DDS_SEC_PROP_CRYPTO_LIBRARY_FINALIZE, "finalize_crypto")
      .property(DDS_SEC_PROP_ACCESS_LIBRARY_PATH, lib("dds_security_ac"))
      .property(DDS_SEC_PROP_ACCESS_LIBRARY_INIT, "init_access_control")
      .property(DDS_SEC_PROP_ACCESS_LIBRARY_FINALIZE, "finalize_access_control")
      .property(DDS_SEC_PROP_AUTH_IDENTITY_CA, file(s.identity_ca))
      .property(DDS_SEC_PROP_AUTH_IDENTITY_CERT, file(s.identity_certificate))
      .property(DDS_SEC_PROP_AUTH_PRIV_KEY, file(s.private_key))
      .property(DDS_SEC_PROP_ACCESS_PERMISSIONS_CA, file(s.permissions_ca))
      .property(DDS_SEC_PROP_ACCESS_GOVERNANCE, file(s.governance))
      .property(DDS_SEC_PROP_ACCESS_PERMISSIONS, file(s.permissions));
}

}  // namespace

Participant::Participant(const DdsOptions& options) : options_(options) {
  options_.validate();
  domain_ = acquire_domain(options_);
  Qos qos;
  if (options_.security.enabled()) add_security(qos, options_.security);
  participant_ = make_entity(
      dds_create_participant(static_cast<dds_domainid_t>(options_.domain_id), qos.get(), nullptr),
      "dds_create_participant(domain " + std::to_string(options_.domain_id) +
          (options_.security.enabled() ? ", with security" : "") + ")");
}

Participant::~Participant() { participant_.reset(); }

Entity create_topic(const Participant& p, const dds_topic_descriptor_t* desc,
                    const std::string& name) {
  return make_entity(dds_create_topic(p.get(), desc, name.c_str(), nullptr, nullptr),
                     "dds_create_topic(" + name + ")");
}

MatchStatus writer_match_status(dds_entity_t writer) {
  dds_publication_matched_status_t m{};
  check(dds_get_publication_matched_status(writer, &m), "dds_get_publication_matched_status");
  dds_offered_incompatible_qos_status_t q{};
  check(dds_get_offered_incompatible_qos_status(writer, &q),
        "dds_get_offered_incompatible_qos_status");
  return {m.current_count, m.total_count, q.total_count, q.last_policy_id};
}

MatchStatus reader_match_status(dds_entity_t reader) {
  dds_subscription_matched_status_t m{};
  check(dds_get_subscription_matched_status(reader, &m), "dds_get_subscription_matched_status");
  dds_requested_incompatible_qos_status_t q{};
  check(dds_get_requested_incompatible_qos_status(reader, &q),
        "dds_get_requested_incompatible_qos_status");
  return {m.current_count, m.total_count, q.total_count, q.last_policy_id};
}

void wall_stamp(std::int64_t wall_ns, std::int32_t& sec, std::uint32_t& nanosec) {
  if (wall_ns < 0) wall_ns = 0;
  sec = static_cast<std::int32_t>(wall_ns / 1000000000);
  nanosec = static_cast<std::uint32_t>(wall_ns % 1000000000);
}

void seconds_stamp(double t_s, std::int32_t& sec, std::uint32_t& nanosec) {
  if (!std::isfinite(t_s) || t_s < 0.0 || t_s > 2.1e9) {
    sec = 0;
    nanosec = 0;
    return;
  }
  const double whole = std::floor(t_s);
  sec = static_cast<std::int32_t>(whole);
  auto ns = static_cast<std::int64_t>(std::llround((t_s - whole) * 1e9));
  if (ns >= 1000000000) {
    ++sec;
    ns -= 1000000000;
  }
  nanosec = static_cast<std::uint32_t>(ns);
}

double stamp_seconds(std::int32_t sec, std::uint32_t nanosec) {
  return static_cast<double>(sec) + static_cast<double>(nanosec) * 1e-9;
}

}  // namespace dds_detail
}  // namespace slamadapt::runtime
