// Fuzz target for what arrives over DDS: serialized samples (the bytes of a DATA submessage's
// payload: a 4-byte encapsulation header, then CDR) decoded as Cyclone DDS decodes them on receipt
// (dds_stream_normalize rejects malformed input, dds_stream_read_sample fills the C struct), then
// mapped to the runtime's types by dds_mapping.cpp, as the bridge does for commands and battery
// samples and the `echo` client for state, events and decisions. Any bytes must be rejected or
// decode, map and (commands) validate with a reason, never crash. A known command must survive
// to_sample/from_sample unchanged; a battery reading that is accepted is NaN or in [0, 1].
// Input: one byte choosing the type (modulo 6: command, ROS 2 battery, PX4 battery, state, event,
// decision), then the serialized sample. CTest replays corpus/dds_sample/*.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dds/ddsi/ddsi_cdrstream.h"
#include "dds_mapping.hpp"

namespace {

namespace detail = slamadapt::runtime::dds_detail;

// The type description Cyclone builds for a topic (a ddsi_sertype_default), made from the
// idlc-generated descriptor without a participant: decoding needs only the ops.
class WireType {
 public:
  explicit WireType(const dds_topic_descriptor_t& descriptor) : descriptor_(descriptor) {
    std::memset(&type_, 0, sizeof(type_));
    type_.type.size = descriptor.m_size;
    type_.type.align = descriptor.m_align;
    type_.type.flagset = descriptor.m_flagset;
    type_.type.ops.nops = dds_stream_countops(descriptor.m_ops, descriptor.m_nkeys, descriptor.m_keys);
    type_.type.ops.ops = const_cast<std::uint32_t*>(descriptor.m_ops);
    // opt_size_xcdr1/2 stay 0: always the member-by-member read, which handles strings.
  }

  /// Decodes `bytes` into `sample` (zeroed, of this type); false when Cyclone would reject them.
  /// On true the caller frees the sample's contents with free_contents().
  bool decode(const std::uint8_t* bytes, std::size_t size, void* sample) const {
    if (size < 4 || size - 4 > 0xffffffu) return false;
    // Encapsulation identifier, big-endian on the wire: CDR_BE 0, CDR_LE 1, CDR2_BE 6, CDR2_LE 7.
    const unsigned id = (unsigned(bytes[0]) << 8) | bytes[1];
    bool little = false;
    std::uint32_t xcdr = 0;
    switch (id) {
      case 0x0000: little = false; xcdr = 1; break;
      case 0x0001: little = true; xcdr = 1; break;
      case 0x0006: little = false; xcdr = 2; break;
      case 0x0007: little = true; xcdr = 2; break;
      default: return false;
    }
    const auto payload = std::uint32_t(size - 4);
    std::vector<std::uint64_t> aligned(payload / 8 + 1);  // CDR alignment is relative to this
    std::memcpy(aligned.data(), bytes + 4, payload);
    const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
    std::uint32_t actual = 0;
    if (!dds_stream_normalize(aligned.data(), payload, bswap, xcdr, &type_, false, &actual)) {
      return false;
    }
    dds_istream_t in;
    dds_istream_init(&in, actual, aligned.data(), xcdr);
    dds_stream_read_sample(&in, sample, &type_);
    dds_istream_fini(&in);
    return true;
  }

  void free_contents(void* sample) const { dds_sample_free(sample, &descriptor_, DDS_FREE_CONTENTS); }

 private:
  const dds_topic_descriptor_t& descriptor_;
  ddsi_sertype_default type_;
};

template <typename Sample>
struct Decoded {
  Sample sample{};
  bool ok = false;
  const WireType& type;
  Decoded(const WireType& t, const std::uint8_t* bytes, std::size_t size) : type(t) {
    ok = type.decode(bytes, size, &sample);
  }
  ~Decoded() {
    if (ok) type.free_contents(&sample);
  }
  Decoded(const Decoded&) = delete;
  Decoded& operator=(const Decoded&) = delete;
};

bool same_number(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "dds_sample: %s\n", what);
  std::abort();
}

void check_command(const detail::CommandSample& sample) {
  detail::ParsedCommand parsed;
  detail::from_sample(sample, parsed);
  if (!parsed.kind_known) return;  // the bridge rejects it naming the kind
  const std::vector<std::string> profiles = {"fast", "accurate"};
  const auto result = slamadapt::runtime::validate_dds_command(parsed.command, profiles);
  if (!result.accepted && result.reason.empty()) fail("rejected command without a reason");
  detail::CommandSample out{};
  detail::to_sample(parsed.command, out);
  detail::ParsedCommand again;
  detail::from_sample(out, again);
  const auto& a = parsed.command;
  const auto& b = again.command;
  if (!again.kind_known || a.kind != b.kind || a.profile != b.profile || a.origin != b.origin ||
      a.id != b.id || !same_number(a.ate_target_m, b.ate_target_m)) {
    fail("command changed in to_sample/from_sample");
  }
}

template <typename Sample>
void check_battery(const Sample& sample) {
  slamadapt::runtime::DdsBatteryReading reading;
  std::string problem;
  if (detail::to_reading(sample, reading, problem)) {
    if (!(std::isnan(reading.soc) || (reading.soc >= 0.0 && reading.soc <= 1.0))) {
      fail("accepted battery reading outside [0, 1]");
    }
  } else if (problem.empty()) {
    fail("refused battery sample without a reason");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const WireType command(slamadapt_msgs_msg_dds__Command__desc);
  static const WireType ros2_battery(sensor_msgs_msg_dds__BatteryState__desc);
  static const WireType px4_battery(px4_msgs_msg_dds__BatteryStatus__desc);
  static const WireType state(slamadapt_msgs_msg_dds__State__desc);
  static const WireType event(slamadapt_msgs_msg_dds__AdaptationEvent__desc);
  static const WireType decision(slamadapt_msgs_msg_dds__FrameDecision__desc);
  if (size < 1) return 0;
  const std::uint8_t* bytes = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 6) {
    case 0: {
      const Decoded<detail::CommandSample> d(command, bytes, n);
      if (d.ok) check_command(d.sample);
      break;
    }
    case 1: {
      const Decoded<detail::Ros2BatterySample> d(ros2_battery, bytes, n);
      if (d.ok) check_battery(d.sample);
      break;
    }
    case 2: {
      const Decoded<detail::Px4BatterySample> d(px4_battery, bytes, n);
      if (d.ok) check_battery(d.sample);
      break;
    }
    case 3: {
      const Decoded<detail::StateSample> d(state, bytes, n);
      slamadapt::runtime::RuntimeState s;
      if (d.ok) detail::from_sample(d.sample, s);
      break;
    }
    case 4: {
      const Decoded<detail::EventSample> d(event, bytes, n);
      slamadapt::runtime::AdaptationEvent e;
      if (d.ok) detail::from_sample(d.sample, e);
      break;
    }
    case 5: {
      const Decoded<detail::DecisionSample> d(decision, bytes, n);
      slamadapt::runtime::FrameDecision fd;
      if (d.ok) detail::from_sample(d.sample, fd);
      break;
    }
  }
  return 0;
}
