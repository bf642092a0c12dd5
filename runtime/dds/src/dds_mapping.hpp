// Internal: between events.hpp's value types and the idlc-generated DDS samples.
//
// to_sample() fills a DDS sample whose char* fields point into the source object (or into
// `scratch` strings), so the source must outlive the dds_write call; nothing is allocated for
// RuntimeState and FrameDecision. from_sample() copies everything out of a (loaned) sample.
#pragma once

#include <string>

#include "px4_msgs.h"
#include "sensor_msgs.h"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/core/events.hpp"
#include "slamadapt_msgs.h"

namespace slamadapt::runtime::dds_detail {

using StateSample = slamadapt_msgs_msg_dds__State_;
using EventSample = slamadapt_msgs_msg_dds__AdaptationEvent_;
using DecisionSample = slamadapt_msgs_msg_dds__FrameDecision_;
using CommandSample = slamadapt_msgs_msg_dds__Command_;
using Ros2BatterySample = sensor_msgs_msg_dds__BatteryState_;
using Px4BatterySample = px4_msgs_msg_dds__BatteryStatus_;
using ImageSample = sensor_msgs_msg_dds__Image_;
using CameraInfoSample = sensor_msgs_msg_dds__CameraInfo_;

void to_sample(const RuntimeState& s, StateSample& out);
void from_sample(const StateSample& in, RuntimeState& s);

/// `sequence_number` is the topic's sample number (see dds_bridge.hpp), not event.sequence.
void to_sample(const AdaptationEvent& e, std::uint64_t sequence_number, EventSample& out);
/// Sets e.sequence to the sample's sequence_number.
void from_sample(const EventSample& in, AdaptationEvent& e);

void to_sample(const FrameDecision& d, DecisionSample& out);
/// Unknown reason strings map to kInvalidFrame with `kept` as received.
void from_sample(const DecisionSample& in, FrameDecision& d);

/// At most this many bytes of a command's string fields (kind, profile, origin) are taken: a
/// longer field is cut to this here and the command refused, so that no sample from any
/// participant can make an event, a log line or an answer longer than this.
inline constexpr std::size_t kMaxCommandFieldBytes = 256;

/// `kind_name` keeps the command's kind as received; `kind_known` false when it is unknown.
/// `too_long` names the first field over kMaxCommandFieldBytes ("" when none is).
struct ParsedCommand {
  Command command;
  bool kind_known = false;
  std::string kind_name;
  std::string too_long;
};
void from_sample(const CommandSample& in, ParsedCommand& out);
void to_sample(const Command& c, CommandSample& out);

/// Converts a battery sample; false with `problem` set when a value is out of range.
bool to_reading(const Ros2BatterySample& in, DdsBatteryReading& out, std::string& problem);
bool to_reading(const Px4BatterySample& in, DdsBatteryReading& out, std::string& problem);

}  // namespace slamadapt::runtime::dds_detail
