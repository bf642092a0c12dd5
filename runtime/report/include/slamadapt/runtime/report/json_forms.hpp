// The one JSON form of each thing a run reports, the same in events.jsonl, in `slamadapt echo` and
// in any program that logs them: an event (versioned by kEventSchemaVersion), the runtime's state,
// a frame's decision. One object per call, one line, no trailing newline; NaN and infinities are
// null (JSON has neither); bytes of a string that are not UTF-8 are written as U+FFFD.
//
//   event:    {"schema_version":1,"sequence":..,"kind":..,"t_s":..,"frame_index":..,"wall_ns":..,
//              "reason":..[,"from_profile"][,"to_profile"][,"divergence":{"intensity","depth"}]
//              [,"bound":{"intensity","depth"}][,"apply_cost"][,"command","command_id","command_origin"]}
#pragma once

#include <string>

#include "slamadapt/runtime/core/events.hpp"

namespace slamadapt::runtime {

/// Bumped when a member of the event form is renamed or removed (adding one keeps the version).
inline constexpr int kEventSchemaVersion = 1;

[[nodiscard]] std::string event_json(const AdaptationEvent& event);
[[nodiscard]] std::string state_json(const RuntimeState& state);
[[nodiscard]] std::string decision_json(const FrameDecision& decision);

}  // namespace slamadapt::runtime
