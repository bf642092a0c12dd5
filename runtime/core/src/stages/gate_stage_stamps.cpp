// The gate stage's stamp screening (see stamp_check.hpp and RuntimeOptions::max_stamp_step_s): a
// frame whose stamp is unusable is dropped with DecisionReason::kBadStamp before any work is done
// for it; a jump of the stream's clock is reported once per jump.
#include <string>

#include "gate_stage.hpp"
#include "slamadapt/base/output_file.hpp"

namespace slamadapt::runtime::detail {

bool GateStage::screen_stamp(const InputEntry& entry, const Frame& frame) {
  const double previous_s = stamps_.last_s();
  const StampVerdict verdict = stamps_.check(frame.t_s);
  if (verdict == StampVerdict::kJump) {
    AdaptationEvent e;
    e.kind = EventKind::kStampJump;
    e.t_s = frame.t_s;
    e.frame_index = frame.index;
    append_format(e.reason,
                  "frame %lld: the stamp jumped by %.6g s (from %.6f to %.6f; limit %g s, "
                  "RuntimeOptions::max_stamp_step_s); the battery's clock skips the gap",
                  static_cast<long long>(frame.index), frame.t_s - previous_s, previous_s,
                  frame.t_s, options_.max_stamp_step_s);
    sink_.post_event(std::move(e));
  }
  if (is_usable(verdict)) return true;

  ++bad_stamps_;
  sink_.counters().dropped_invalid.fetch_add(1);
  if (bad_stamps_ == 1 || bad_stamps_ % 1000 == 0) {
    AdaptationEvent e;
    e.kind = EventKind::kBadStamp;
    e.frame_index = frame.index;
    append_format(e.reason, "frame %lld: stamp %.17g is %s; dropped (%llu so far)",
                  static_cast<long long>(frame.index), frame.t_s, describe(verdict),
                  static_cast<unsigned long long>(bad_stamps_));
    sink_.post_event(std::move(e));
  }
  post_drop(DropNote{entry.sequence, frame.t_s, frame.index, entry.arrival_ns},
            DecisionReason::kBadStamp);
  pool_.release(entry.slot);
  return false;
}

}  // namespace slamadapt::runtime::detail
